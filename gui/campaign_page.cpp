#include "gui/campaign_page.h"

#include <QComboBox>
#include <QFile>
#include <QFontDatabase>
#include <QHBoxLayout>
#include <QLabel>
#include <QListWidget>
#include <QPlainTextEdit>
#include <QSplitter>
#include <QTextBlock>
#include <QTimer>
#include <QVBoxLayout>
#include <filesystem>

#include "common/input_error.h"
#include "common/text_file.h"
#include "gui/time_chart.h"
#include "profiles/chamber_profile.h"

namespace tvac::gui {

CampaignPage::CampaignPage(QWidget* parent)
    : QWidget(parent),
      editor_(new QPlainTextEdit),
      problems_(new QListWidget),
      summary_(new QLabel),
      tests_(new QComboBox),
      preview_(new TimeChart("Profile preview", "temperature (°C)", "pressure (kPa)")),
      debounce_(new QTimer(this)) {
  editor_->setFont(QFontDatabase::systemFont(QFontDatabase::FixedFont));
  editor_->setLineWrapMode(QPlainTextEdit::NoWrap);
  editor_->setPlaceholderText("Open a campaign file (File > Open campaign, Ctrl+O)");
  problems_->setMaximumHeight(110);
  summary_->setWordWrap(true);
  summary_->setTextInteractionFlags(Qt::TextSelectableByMouse);
  summary_->setAlignment(Qt::AlignTop | Qt::AlignLeft);
  preview_->addSeries("temperature set point", QColor(214, 39, 40));
  preview_->addSeries("pressure set point", QColor(31, 119, 180), true, true);

  auto* left = new QWidget;
  auto* lv = new QVBoxLayout(left);
  lv->setContentsMargins(0, 0, 0, 0);
  lv->addWidget(editor_, 1);
  lv->addWidget(new QLabel("Problems (double-click to go to the line):"));
  lv->addWidget(problems_);
  auto* right = new QWidget;
  auto* rv = new QVBoxLayout(right);
  rv->setContentsMargins(0, 0, 0, 0);
  rv->addWidget(summary_);
  auto* row = new QHBoxLayout;
  row->addWidget(new QLabel("Preview test:"));
  row->addWidget(tests_, 1);
  rv->addLayout(row);
  rv->addWidget(preview_, 1);
  auto* split = new QSplitter;
  split->addWidget(left);
  split->addWidget(right);
  split->setStretchFactor(0, 3);
  split->setStretchFactor(1, 2);
  auto* layout = new QVBoxLayout(this);
  layout->addWidget(split);

  debounce_->setSingleShot(true);
  debounce_->setInterval(300);
  connect(debounce_, &QTimer::timeout, this, &CampaignPage::validate);
  connect(editor_, &QPlainTextEdit::textChanged, debounce_, qOverload<>(&QTimer::start));
  connect(tests_, qOverload<int>(&QComboBox::currentIndexChanged), this,
          &CampaignPage::showPreview);
  connect(problems_, &QListWidget::itemDoubleClicked, this, [this](QListWidgetItem* item) {
    const int line = item->data(Qt::UserRole).toInt();
    if (line <= 0) return;
    QTextCursor c(editor_->document()->findBlockByNumber(line - 1));
    editor_->setTextCursor(c);
    editor_->setFocus();
  });
}

void CampaignPage::open(const QString& path) {
  const std::string text = readTextFile(path.toStdString());  // InputError names the path
  setText(QString::fromStdString(text), path);
}

void CampaignPage::setText(const QString& text, const QString& path) {
  path_ = path;
  editor_->setPlainText(text);
  editor_->document()->setModified(false);
  emit pathChanged(path_);
  validate();
}

bool CampaignPage::save(const QString& path) {
  QFile f(path);
  if (!f.open(QIODevice::WriteOnly | QIODevice::Truncate) ||
      f.write(editor_->toPlainText().toUtf8()) < 0 || !f.flush()) {
    problems_->clear();
    problems_->addItem(path + ": cannot write the file: " + f.errorString());
    return false;
  }
  path_ = path;
  editor_->document()->setModified(false);
  emit pathChanged(path_);
  validate();
  return true;
}

QString CampaignPage::text() const { return editor_->toPlainText(); }

bool CampaignPage::modified() const { return editor_->document()->isModified(); }

QStringList CampaignPage::problems() const {
  QStringList out;
  for (int i = 0; i < problems_->count(); ++i) out << problems_->item(i)->text();
  return out;
}

void CampaignPage::validate() {
  debounce_->stop();
  problems_->clear();
  QList<QTextEdit::ExtraSelection> marks;
  const QString file = path_.isEmpty() ? QStringLiteral("untitled.toml") : path_;
  try {
    campaign_ = campaign::parseCampaign(editor_->toPlainText().toStdString(), file.toStdString());
  } catch (const InputError& e) {
    campaign_.reset();
    auto* item = new QListWidgetItem(QString::fromStdString(e.what()));
    item->setForeground(QColor(190, 30, 30));
    // The line in this file; an error inside a profile names the profile's own file and line.
    const int line = e.file() == file.toStdString() ? e.line() : 0;
    item->setData(Qt::UserRole, line);
    problems_->addItem(item);
    if (line > 0) {
      QTextEdit::ExtraSelection mark;
      mark.format.setBackground(QColor(255, 220, 220));
      mark.format.setProperty(QTextFormat::FullWidthSelection, true);
      mark.cursor = QTextCursor(editor_->document()->findBlockByNumber(line - 1));
      marks.append(mark);
    }
  }
  editor_->setExtraSelections(marks);
  tests_->blockSignals(true);
  tests_->clear();
  if (campaign_) {
    const auto& c = *campaign_;
    QString s = "<b>" + QString::fromStdString(c.name).toHtmlEscaped() + "</b><br>";
    for (const auto& [role, ic] : c.instruments) {
      s +=
          QString::fromStdString(role + ": " + ic.driver + " on " + ic.connection).toHtmlEscaped() +
          "<br>";
    }
    s += QString("estimator: %1, model %2<br>")
             .arg(QString::fromStdString(c.estimator.name), QString::fromStdString(c.model.name));
    s += QString("%1 tests, %2 acceptance limits, %3 safety limits; record %4")
             .arg(c.tests.size())
             .arg(c.limits.size())
             .arg(c.safety.size())
             .arg(QString::fromStdString(c.results_path).toHtmlEscaped());
    summary_->setText(s);
    for (std::size_t i = 0; i < c.tests.size(); ++i) {
      tests_->addItem(QString("%1. %2 (%3)")
                          .arg(i + 1)
                          .arg(QString::fromStdString(c.tests[i].profile.name),
                               QString::fromStdString(c.tests[i].profile_spec)));
    }
  } else {
    summary_->setText("<i>The campaign has a problem: see the list below the editor.</i>");
  }
  tests_->blockSignals(false);
  showPreview(campaign_ && !campaign_->tests.empty() ? 0 : -1);
  emit validated(campaign_.has_value());
}

void CampaignPage::showPreview(int test) {
  preview_->clearData();
  if (!campaign_ || test < 0 || test >= static_cast<int>(campaign_->tests.size())) {
    preview_->chart()->setTitle("Profile preview");
    preview_->redraw();
    return;
  }
  const auto& profile = campaign_->tests[static_cast<std::size_t>(test)].profile;
  std::vector<double> t, temp, pressure;
  int segment = -1;
  for (const auto& [time, sp] : profiles::sampleNominal(profile, 1.0)) {
    t.push_back(time);
    temp.push_back(sp.temperature_c);
    pressure.push_back(sp.pressure_kpa);
    if (sp.segment != segment) {
      segment = sp.segment;
      if (time > 0) preview_->addMarker(time, QColor(150, 150, 150));
    }
  }
  preview_->setData(0, t, temp);
  preview_->setData(1, t, pressure);
  preview_->chart()->setTitle(QString("Profile preview: %1, %2 s")
                                  .arg(QString::fromStdString(profile.name))
                                  .arg(profile.nominalDuration_s(), 0, 'f', 0));
  preview_->showAll();
}

}  // namespace tvac::gui
