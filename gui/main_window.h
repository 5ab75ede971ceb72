#pragma once
/// The operator's window: Campaign, Instruments, Run, Review and Lab tabs, a menu with the file and
/// run commands and their shortcuts (Ctrl+O open, Ctrl+S save, Ctrl+R start, Ctrl+P pause or
/// resume, Ctrl+Shift+A abort, Ctrl+Shift+O open a record), settings kept between sessions
/// (QSettings: window geometry, last campaign and record, simulate, speed, tab).

#include <QMainWindow>

#include "bench/campaign_run.h"
#include "bench/simulators.h"

class QTabWidget;
class QLabel;

namespace tvac::gui {

class CampaignPage;
class InstrumentsPage;
class RunPage;
class ReviewPage;
class LabPage;

class MainWindow : public QMainWindow {
  Q_OBJECT

 public:
  /// `start_simulators`: how this program starts simulated instruments (empty: it cannot).
  /// `make_observer`: how it links a run to the lab (empty: it does not).
  explicit MainWindow(bench::StartSimulators start_simulators = {},
                      decltype(bench::RunOptions::make_observer) make_observer = {},
                      QWidget* parent = nullptr);

  /// Opens a campaign file; a problem is shown, not thrown.
  bool openCampaign(const QString& path);
  /// Opens a record (or a lab run) on the Review tab, and shows that tab unless `show` is false
  /// (the record a run just wrote: the Run tab keeps its end state in view).
  /// `secrets_file`: for a run of the lab database, where its password is (docs/lab.md); none:
  /// the Lab tab's, else TVAC_LAB_DATABASE_PASSWORD / TVAC_LAB_SECRETS.
  bool openRecord(const QString& path, bool show = true, const QString& secrets_file = {});

  CampaignPage* campaignPage() const { return campaign_; }
  InstrumentsPage* instrumentsPage() const { return instruments_; }
  RunPage* runPage() const { return run_; }
  ReviewPage* reviewPage() const { return review_; }
  LabPage* labPage() const { return lab_; }
  QTabWidget* tabs() const { return tabs_; }
  QString statusText() const;

 protected:
  void closeEvent(QCloseEvent* event) override;

 private:
  void buildMenus();
  void saveCampaign(bool ask_path);
  void restoreSettings();
  void showMessage(const QString& text);

  QTabWidget* tabs_;
  CampaignPage* campaign_;
  InstrumentsPage* instruments_;
  RunPage* run_;
  ReviewPage* review_;
  LabPage* lab_;
  QLabel* status_;
};

}  // namespace tvac::gui
