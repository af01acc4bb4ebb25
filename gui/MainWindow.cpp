// MainWindow: builds the pages, wires their hand-over and errors, and keeps the settings.
#include "gui/MainWindow.h"

#include <QAction>
#include <QCloseEvent>
#include <QHBoxLayout>
#include <QKeySequence>
#include <QListWidget>
#include <QMessageBox>
#include <QSettings>
#include <QStackedWidget>
#include <QStatusBar>

#include "gui/CameraPage.h"
#include "gui/CurationPage.h"
#include "gui/DarkPage.h"
#include "gui/FitPage.h"
#include "gui/PreviewPage.h"
#include "gui/StudioSession.h"

namespace flame::gui {

MainWindow::MainWindow(QWidget* parent) : QMainWindow(parent) {
  setWindowTitle("Flame Studio");
  session_ = new StudioSession(this);
  camera_ = new CameraPage(*session_);
  dark_ = new DarkPage(*session_, *camera_);
  curation_ = new CurationPage(*session_);
  fit_ = new FitPage(*session_);
  preview_ = new PreviewPage(*session_);

  sidebar_ = new QListWidget;
  sidebar_->setObjectName("sidebar");
  sidebar_->setFixedWidth(150);
  stack_ = new QStackedWidget;
  const QString names[PageCount] = {"Camera", "Dark frames", "Curation", "Fit && learn", "Preview"};
  QWidget* pages[PageCount] = {camera_, dark_, curation_, fit_, preview_};
  for (int i = 0; i < PageCount; ++i) {
    sidebar_->addItem(QString(names[i]).replace("&&", "&"));
    stack_->addWidget(pages[i]);
  }
  sidebar_->setCurrentRow(0);
  connect(sidebar_, &QListWidget::currentRowChanged, stack_, &QStackedWidget::setCurrentIndex);

  auto* central = new QWidget;
  auto* layout = new QHBoxLayout(central);
  layout->setContentsMargins(4, 4, 4, 4);
  layout->addWidget(sidebar_);
  layout->addWidget(stack_, 1);
  setCentralWidget(central);
  statusBar()->showMessage("Ready");

  for (QObject* p : {static_cast<QObject*>(camera_), static_cast<QObject*>(dark_), static_cast<QObject*>(curation_),
                     static_cast<QObject*>(fit_), static_cast<QObject*>(preview_)}) {
    connect(p, SIGNAL(errorOccurred(QString)), this, SLOT(showError(QString)));
    connect(p, SIGNAL(message(QString)), this, SLOT(showMessage(QString)));
  }

  auto* record = new QAction("Record", this);
  record->setShortcut(QKeySequence("Ctrl+R"));
  connect(record, &QAction::triggered, camera_, &CameraPage::toggleRecording);
  auto* snapshot = new QAction("Snapshot", this);
  snapshot->setShortcut(QKeySequence("Ctrl+S"));
  connect(snapshot, &QAction::triggered, this, [this] { camera_->snapshot(); });
  auto* play = new QAction("Play/pause", this);
  play->setShortcut(QKeySequence(Qt::Key_Space));
  connect(play, &QAction::triggered, this, &MainWindow::playPause);
  for (QAction* a : {record, snapshot, play}) {
    a->setShortcutContext(Qt::WindowShortcut);
    addAction(a);
  }

  QSettings settings;
  restoreGeometry(settings.value("window/geometry").toByteArray());
  if (!settings.contains("window/geometry")) resize(1280, 820);
  camera_->loadSettings(settings);
  dark_->loadSettings(settings);
  fit_->loadSettings(settings);
  preview_->loadSettings(settings);
  sidebar_->setCurrentRow(settings.value("window/page", 0).toInt());
}

MainWindow::~MainWindow() = default;

void MainWindow::startDefaultSource() { camera_->openDefaultSource(); }

void MainWindow::showPage(Page p) { sidebar_->setCurrentRow(p); }

QWidget* MainWindow::page(Page p) const { return stack_->widget(p); }

void MainWindow::playPause() {
  if (stack_->currentWidget() == preview_)
    preview_->togglePlay();
  else
    camera_->toggleLive();
}

void MainWindow::showError(const QString& message) {
  lastError_ = message;
  ++errors_;
  statusBar()->showMessage(message, 15000);
  if (!errorBox_) {
    errorBox_ = new QMessageBox(QMessageBox::Warning, "Flame Studio", message, QMessageBox::Ok, this);
    errorBox_->setModal(false);
  }
  errorBox_->setText(message);
  errorBox_->show();
}

void MainWindow::showMessage(const QString& message) { statusBar()->showMessage(message, 8000); }

void MainWindow::saveSettings() {
  QSettings settings;
  settings.setValue("window/geometry", saveGeometry());
  settings.setValue("window/page", sidebar_->currentRow());
  camera_->saveSettings(settings);
  dark_->saveSettings(settings);
  fit_->saveSettings(settings);
  preview_->saveSettings(settings);
}

void MainWindow::closeEvent(QCloseEvent* event) {
  saveSettings();
  camera_->stopRecording();
  event->accept();
}

}  // namespace flame::gui
