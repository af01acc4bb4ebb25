// flamestudio: the Qt studio — capture, dark frames, curation, fit and learn, preview — over the flamectl libraries.
#include <QApplication>

#include "capture/QuietLibraries.h"
#include "gui/MainWindow.h"

int main(int argc, char** argv) {
  flame::capture::quietLibraries();  // before Qt starts its threads: it sets an environment variable
  QApplication app(argc, argv);
  QApplication::setOrganizationName("FlameStudio");
  QApplication::setApplicationName("flamestudio");
  flame::gui::MainWindow window;
  window.show();
  window.startDefaultSource();
  return QApplication::exec();
}
