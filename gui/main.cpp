// tvac-bench-gui: the operator's window (docs/gui.md).

#include <QApplication>
#include <QSettings>
#include <iostream>

#include "apps/simulators.h"
#include "common/args.h"
#include "gui/main_window.h"
#include "version.h"

int main(int argc, char** argv) {
  std::vector<std::string> argv_list(argv + 1, argv + argc);
  tvac::Args args("tvac-bench-gui",
                  "The operator's window: edit and check a campaign, connect the instruments (or\n"
                  "their simulators), run the campaign with live plots, review recorded runs,\n"
                  "rerun the estimator and write reports. Qt options (-platform, ...) pass on.",
                  {},
                  {{"campaign", "FILE", "open this campaign file"},
                   {"record", "FILE", "open this campaign record for review"}});
  try {
    // Qt's own options (e.g. -platform offscreen) are for QApplication, not for us.
    std::vector<std::string> ours;
    for (std::size_t i = 0; i < argv_list.size(); ++i) {
      if (argv_list[i].starts_with("--")) ours.push_back(argv_list[i]);
      if (argv_list[i].starts_with("--") && argv_list[i].find('=') == std::string::npos &&
          argv_list[i] != "--help" && i + 1 < argv_list.size()) {
        ours.push_back(argv_list[++i]);
      }
    }
    if (!args.parse(ours)) return 0;
  } catch (const tvac::UsageError& e) {
    std::cerr << e.what() << "\n";
    return 2;
  }
  QApplication::setHighDpiScaleFactorRoundingPolicy(
      Qt::HighDpiScaleFactorRoundingPolicy::PassThrough);
  QApplication app(argc, argv);
  QApplication::setOrganizationName("tvac-bench");
  QApplication::setApplicationName("tvac-bench-gui");
  QApplication::setApplicationVersion(tvac::kVersion);
  tvac::gui::MainWindow window(tvac::apps::startSimulators);
  const QSettings settings;
  const QString campaign = QString::fromStdString(
      args.value("campaign", settings.value("campaign").toString().toStdString()));
  if (!campaign.isEmpty()) window.openCampaign(campaign);
  const QString record = QString::fromStdString(args.value("record", ""));
  if (!record.isEmpty()) window.openRecord(record);
  window.resize(1400, 900);
  window.show();
  return app.exec();
}
