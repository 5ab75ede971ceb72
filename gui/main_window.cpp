#include "gui/main_window.h"

#include <QAction>
#include <QApplication>
#include <QCloseEvent>
#include <QDialog>
#include <QDialogButtonBox>
#include <QDir>
#include <QFileDialog>
#include <QFileInfo>
#include <QFormLayout>
#include <QLabel>
#include <QLineEdit>
#include <QMenuBar>
#include <QMessageBox>
#include <QSettings>
#include <QStatusBar>
#include <QTabWidget>

#include "common/url.h"
#include "gui/bench_worker.h"
#include "gui/campaign_page.h"
#include "gui/instruments_page.h"
#include "gui/lab_page.h"
#include "gui/review_page.h"
#include "gui/run_page.h"
#include "lab/lab_database.h"
#include "lab/secrets.h"
#include "version.h"

namespace tvac::gui {

MainWindow::MainWindow(bench::StartSimulators start_simulators,
                       decltype(bench::RunOptions::make_observer) make_observer, QWidget* parent)
    : QMainWindow(parent),
      tabs_(new QTabWidget),
      campaign_(new CampaignPage),
      instruments_(new InstrumentsPage),
      run_(new RunPage),
      review_(new ReviewPage),
      lab_(new LabPage),
      status_(new QLabel) {
  setWindowTitle("tvac-bench");
  instruments_->setSimulatorStarter(start_simulators);
  run_->setSimulatorStarter(start_simulators);
  run_->setObserverMaker(std::move(make_observer));
  tabs_->addTab(campaign_, "&Campaign");
  tabs_->addTab(instruments_, "&Instruments");
  tabs_->addTab(run_, "&Run");
  tabs_->addTab(review_, "Re&view");
  tabs_->addTab(lab_, "&Lab");
  setCentralWidget(tabs_);
  statusBar()->addWidget(status_, 1);
  buildMenus();

  connect(campaign_, &CampaignPage::validated, this, [this](bool ok) {
    run_->setCampaign(campaign_->path(),
                      ok && !campaign_->path().isEmpty() && !campaign_->modified());
    instruments_->setCampaign(campaign_->campaign());
    if (!ok) showMessage("The campaign has a problem: " + campaign_->problems().value(0));
  });
  connect(campaign_, &CampaignPage::pathChanged, this, [this](const QString& path) {
    setWindowTitle(path.isEmpty() ? "tvac-bench" : "tvac-bench: " + path);
  });
  connect(instruments_, &InstrumentsPage::simulateChanged, run_, &RunPage::setSimulate);
  connect(run_, &RunPage::runActive, instruments_, &InstrumentsPage::setRunActive);
  connect(run_, &RunPage::progressed, this,
          [this](const bench::Progress& p) { instruments_->showStatuses(p.instruments); });
  connect(run_, &RunPage::finished, this, [this](int code) {
    showMessage(QString("Run finished, exit code %1; record %2").arg(code).arg(run_->recordPath()));
    // The record just written is ready for review.
    if (!run_->recordPath().isEmpty()) openRecord(run_->recordPath(), false);
  });
  connect(review_, &ReviewPage::message, this, &MainWindow::showMessage);
  connect(lab_, &LabPage::message, this, &MainWindow::showMessage);
  restoreSettings();
}

void MainWindow::buildMenus() {
  auto* file = menuBar()->addMenu("&File");
  auto add = [this](QMenu* menu, const QString& text, const QKeySequence& keys, auto slot) {
    auto* a = menu->addAction(text);
    a->setShortcut(keys);
    a->setShortcutContext(Qt::ApplicationShortcut);
    connect(a, &QAction::triggered, this, slot);
    addAction(a);  // active whichever tab has the focus
    return a;
  };
  add(file, "&Open campaign...", QKeySequence::Open, [this] {
    const QString path = QFileDialog::getOpenFileName(this, "Open a campaign", campaign_->path(),
                                                      "Campaigns (*.toml);;All files (*)");
    if (!path.isEmpty()) openCampaign(path);
  });
  add(file, "&Save campaign", QKeySequence::Save, [this] { saveCampaign(false); });
  add(file, "Save campaign &as...", QKeySequence::SaveAs, [this] { saveCampaign(true); });
  add(file, "Open &record...", QKeySequence("Ctrl+Shift+O"), [this] {
    const QString path =
        QFileDialog::getOpenFileName(this, "Open a campaign record", review_->recordPath(),
                                     "Campaign records (*.db);;All files (*)");
    if (!path.isEmpty()) openRecord(path);
  });
  add(file, "Open a run of the &lab database...", QKeySequence("Ctrl+Shift+L"), [this] {
    // The run's address and the secrets file with the database's password (the Lab tab's by
    // default); a problem is shown whole, not cut to the status bar's width.
    QDialog dialog(this);
    dialog.setWindowTitle("Open a run of the lab database");
    auto* url = new QLineEdit(&dialog);
    url->setPlaceholderText("postgresql://user@host/db/run/UUID");
    url->setMinimumWidth(480);
    auto* secrets = new QLineEdit(QSettings().value("lab/secrets").toString(), &dialog);
    secrets->setPlaceholderText("secrets file (or TVAC_LAB_DATABASE_PASSWORD)");
    auto* form = new QFormLayout(&dialog);
    form->addRow(new QLabel("tvac-bench lab runs lists the runs (docs/lab.md)."));
    form->addRow("Run", url);
    form->addRow("Secrets", secrets);
    auto* buttons = new QDialogButtonBox(QDialogButtonBox::Open | QDialogButtonBox::Cancel);
    form->addRow(buttons);
    connect(buttons, &QDialogButtonBox::accepted, &dialog, &QDialog::accept);
    connect(buttons, &QDialogButtonBox::rejected, &dialog, &QDialog::reject);
    if (dialog.exec() != QDialog::Accepted || url->text().isEmpty()) return;
    if (!openRecord(url->text().trimmed(), true, secrets->text().trimmed()))
      QMessageBox::warning(this, "Open a run of the lab database", statusText());
  });
  file->addSeparator();
  add(file, "&Quit", QKeySequence::Quit, [this] { close(); });
  auto* run = menuBar()->addMenu("&Run");
  add(run, "&Start", QKeySequence("Ctrl+R"), [this] {
    tabs_->setCurrentWidget(run_);
    run_->start();
  });
  add(run, "&Pause / resume", QKeySequence("Ctrl+P"), [this] { run_->togglePause(); });
  add(run, "&Abort...", QKeySequence("Ctrl+Shift+A"), [this] { run_->abort(); });
  auto* help = menuBar()->addMenu("&Help");
  add(help, "&About", QKeySequence(), [this] {
    QMessageBox::about(this, "tvac-bench",
                       QString("tvac-bench %1\nThermal-vacuum chamber test bench controller.\n"
                               "Documentation: docs/ in the source tree.")
                           .arg(kVersion));
  });
}

bool MainWindow::openCampaign(const QString& path) {
  try {
    campaign_->open(path);
  } catch (const std::exception& e) {
    showMessage(QString::fromStdString(e.what()));
    return false;
  }
  QSettings().setValue("campaign", QFileInfo(path).absoluteFilePath());
  tabs_->setCurrentWidget(campaign_);
  return true;
}

bool MainWindow::openRecord(const QString& path, bool show, const QString& secrets_file) {
  try {
    if (lab::isLabAddress(path.toStdString())) {
      // A run of the lab database, copied into a record of its own (docs/lab.md).
      const QString file =
          secrets_file.isEmpty() ? QSettings().value("lab/secrets").toString() : secrets_file;
      const auto secrets = lab::loadSecrets(file.toStdString());
      const auto dir = QDir::temp().filePath("tvac-bench-lab-runs").toStdString();
      review_->openRecord(QString::fromStdString(
          lab::fetchRun(path.toStdString(), secrets.database_password, dir)));
      showMessage("opened " + QString::fromStdString(redactedUrl(path.toStdString())));
      if (show) tabs_->setCurrentWidget(review_);
      return true;
    }
    review_->openRecord(path);
  } catch (const std::exception& e) {
    showMessage(QString::fromStdString(e.what()));
    return false;
  }
  // Kept whole: a relative path means another file once the window starts elsewhere.
  QSettings().setValue("record", QFileInfo(path).absoluteFilePath());
  if (show) tabs_->setCurrentWidget(review_);
  return true;
}

void MainWindow::saveCampaign(bool ask_path) {
  QString path = campaign_->path();
  if (ask_path || path.isEmpty()) {
    path = QFileDialog::getSaveFileName(this, "Save the campaign", path, "Campaigns (*.toml)");
    if (path.isEmpty()) return;
  }
  if (campaign_->save(path)) {
    showMessage("saved " + path);
    QSettings().setValue("campaign", QFileInfo(path).absoluteFilePath());
  } else {
    showMessage(campaign_->problems().value(0));
  }
}

QString MainWindow::statusText() const { return status_->text(); }

void MainWindow::showMessage(const QString& text) {
  status_->setText(text);
  status_->setToolTip(text);  // whole, however narrow the window
}

void MainWindow::restoreSettings() {
  QSettings s;
  restoreGeometry(s.value("geometry").toByteArray());
  instruments_->setSimulate(s.value("simulate", true).toBool());
  run_->setSimulate(instruments_->simulate());
  run_->setTiming({s.value("lockstep", true).toBool(), s.value("pace", 0.0).toDouble()});
  tabs_->setCurrentIndex(s.value("tab", 0).toInt());
}

void MainWindow::closeEvent(QCloseEvent* event) {
  if (run_->running()) {
    const auto answer = QMessageBox::question(
        this, "A run is in progress",
        "Closing aborts the run: the chamber goes to its safe state. Close anyway?");
    if (answer != QMessageBox::Yes) {
      event->ignore();
      return;
    }
    run_->worker()->abort();
  }
  QSettings s;
  s.setValue("geometry", saveGeometry());
  s.setValue("simulate", instruments_->simulate());
  s.setValue("lockstep", run_->timing().lockstep);
  s.setValue("pace", run_->timing().speed);
  s.setValue("tab", tabs_->currentIndex());
  event->accept();
}

}  // namespace tvac::gui
