// tvac-bench-gui: the operator's window (docs/gui.md).

#include <QApplication>
#include <QSettings>

#include "apps/cli/cli.h"
#include "apps/lab_link.h"
#include "apps/start_simulators.h"
#include "gui/main_window.h"
#include "version.h"

int main(int argc, char** argv) {
  tvac::cli::Command window{
      {},
      "",
      "The operator's window: edit and check a campaign, connect the instruments (or\n"
      "their simulators), run the campaign with live plots, review recorded runs,\n"
      "rerun the estimator and write reports. Qt options (-platform, ...) pass on.",
      [](tvac::cli::Options& o) {
        o.option("campaign", "FILE", "open this campaign file");
        o.option("record", "FILE", "open this campaign record for review");
      },
      [&](const tvac::cli::Options& args) {
        QApplication::setHighDpiScaleFactorRoundingPolicy(
            Qt::HighDpiScaleFactorRoundingPolicy::PassThrough);
        QApplication app(argc, argv);
        QApplication::setOrganizationName("tvac-bench");
        QApplication::setApplicationName("tvac-bench-gui");
        QApplication::setApplicationVersion(tvac::kVersion);
        // A campaign with [lab] runs from the window as from the command line: live on the
        // broker and synced into the lab database.
        tvac::gui::MainWindow main_window(
            tvac::apps::startSimulators,
            [](const tvac::campaign::Campaign& c, const std::string& db,
               std::ostream& out) -> std::unique_ptr<tvac::bench::RunObserver> {
              const auto lab = tvac::apps::labSettings(c, {});
              if (!lab) return nullptr;
              return tvac::apps::makeLabLink(*lab, c, db, out);
            });
        const QSettings settings;
        const QString campaign = QString::fromStdString(
            args.value("campaign", settings.value("campaign").toString().toStdString()));
        if (!campaign.isEmpty()) main_window.openCampaign(campaign);
        const QString record = QString::fromStdString(args.value("record", ""));
        if (!record.isEmpty()) main_window.openRecord(record);
        main_window.resize(1400, 900);
        main_window.show();
        return app.exec();
      },
      true};
  return tvac::cli::runProgram({"tvac-bench-gui", "", tvac::kVersion, {window}}, argc, argv);
}
