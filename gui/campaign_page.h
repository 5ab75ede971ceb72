#pragma once
/// The campaign file: edited as text with every check of `loadCampaign` run as you type, each
/// problem listed with its line and the line marked in the editor; a summary of what the file
/// says (instruments, tests, estimator, limits) and a preview of each test's profile.

#include <QWidget>
#include <optional>

#include "campaign/campaign.h"

class QComboBox;
class QLabel;
class QListWidget;
class QPlainTextEdit;
class QTimer;

namespace tvac::gui {

class TimeChart;

class CampaignPage : public QWidget {
  Q_OBJECT

 public:
  explicit CampaignPage(QWidget* parent = nullptr);

  /// Throws InputError naming the file when it cannot be read.
  void open(const QString& path);
  /// Returns false and says why (in the error list) when the file cannot be written.
  bool save(const QString& path);
  void setText(const QString& text, const QString& path);

  QString path() const { return path_; }
  QString text() const;
  bool modified() const;
  /// The campaign as last validated, if it is valid.
  const std::optional<campaign::Campaign>& campaign() const { return campaign_; }
  /// The problems found by the last validation ("line N: ..."), empty when valid.
  QStringList problems() const;
  /// Validates now (normally done 300 ms after the last keystroke).
  void validate();
  QPlainTextEdit* editor() const { return editor_; }
  TimeChart* preview() const { return preview_; }

 signals:
  void validated(bool ok);
  void pathChanged(const QString& path);

 private:
  void showPreview(int test);

  QString path_;
  QPlainTextEdit* editor_;
  QListWidget* problems_;
  QLabel* summary_;
  QComboBox* tests_;
  TimeChart* preview_;
  QTimer* debounce_;
  std::optional<campaign::Campaign> campaign_;
};

}  // namespace tvac::gui
