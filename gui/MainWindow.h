// MainWindow: the studio's window — a sidebar of pages, the status bar, shortcuts, settings and error reporting.
#pragma once

#include <QMainWindow>
#include <QString>

class QListWidget;
class QMessageBox;
class QStackedWidget;

namespace flame::gui {

class CameraPage;
class CurationPage;
class DarkPage;
class FitPage;
class PreviewPage;
class StudioSession;

/// GUI thread. Owns the pages; every page reports errors through showError() (status bar and a
/// non-modal message box: never silent, never blocking a worker).
class MainWindow : public QMainWindow {
  Q_OBJECT
 public:
  enum Page { Camera, Dark, Curation, Fit, Preview, PageCount };

  explicit MainWindow(QWidget* parent = nullptr);
  ~MainWindow() override;

  /// Opens the last source, else fake:demo, else the bundled replay (after the device list arrives).
  void startDefaultSource();
  void showPage(Page page);
  QWidget* page(Page page) const;
  CameraPage& camera() const { return *camera_; }
  DarkPage& dark() const { return *dark_; }
  CurationPage& curation() const { return *curation_; }
  FitPage& fit() const { return *fit_; }
  PreviewPage& preview() const { return *preview_; }
  StudioSession& session() const { return *session_; }

  QString lastError() const { return lastError_; }
  int errorCount() const { return errors_; }

 public slots:
  void showError(const QString& message);
  void showMessage(const QString& message);

 protected:
  void closeEvent(QCloseEvent* event) override;

 private:
  void saveSettings();
  void playPause();

  StudioSession* session_ = nullptr;
  QListWidget* sidebar_ = nullptr;
  QStackedWidget* stack_ = nullptr;
  CameraPage* camera_ = nullptr;
  DarkPage* dark_ = nullptr;
  CurationPage* curation_ = nullptr;
  FitPage* fit_ = nullptr;
  PreviewPage* preview_ = nullptr;
  QMessageBox* errorBox_ = nullptr;
  QString lastError_;
  int errors_ = 0;
};

}  // namespace flame::gui
