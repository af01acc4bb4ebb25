// FeatureBrowser: the open camera's feature tree (categories → features) with search, each writable value edited in
// place.
#pragma once

#include <vector>

#include <QHash>
#include <QString>
#include <QWidget>

#include "capture/Features.h"

class QLabel;
class QLineEdit;
class QTreeWidget;
class QTreeWidgetItem;

namespace flame::gui {

class FeatureValueDelegate;

/// GUI thread only; it never talks to a source. It shows the tree it is given (setFeatures, from
/// CaptureSource::features() read on the SourceController's thread) and asks for a write with
/// setRequested(); the owner sends it to the source and answers with setResult(). Until then the
/// old value stays shown (in italics), so a refused write leaves it as it was.
///
/// Editing, in the Value column of a writable feature: double-click (or F2) opens a spin box for
/// integers and floats (any number: the source checks the range and refuses out-of-range values
/// with a message), a combo box of the entries for enumerations, a line edit for strings; a
/// boolean is a check box; double-clicking a command executes it. Read-only features and features
/// that another feature's value locks (available = false, greyed) open no editor.
class FeatureBrowser : public QWidget {
  Q_OBJECT
 public:
  enum Column { Name, DisplayName, Value, Unit, Range, Access, ColumnCount };

  explicit FeatureBrowser(QWidget* parent = nullptr);
  ~FeatureBrowser() override;

  /// Shows `tree` (depth first, each category before what it holds, as CaptureSource::features()
  /// lists it). The same features in the same order are updated in place (expansion, scrolling and
  /// the search kept); another tree replaces the shown one.
  void setFeatures(std::vector<capture::Feature> tree);
  /// Empties the tree and says why ("no source is open", "replay:…: this source has no camera
  /// features").
  void clear(const QString& why);
  /// The answer to setRequested(name, …): `ok` with the value read back (shown), or not, with the
  /// refusal (the old value shown again; the owner reports the message).
  void setResult(const QString& name, bool ok, const QString& valueOrError);
  /// false (while recording): nothing can be edited.
  void setEditable(bool on);
  bool editable() const { return editable_; }
  /// Shows the features whose name or display name holds `text` (case-insensitive) with the
  /// categories above them; "" shows everything. The search field calls it as it is typed in.
  void setFilter(const QString& text);

  const std::vector<capture::Feature>& features() const { return features_; }
  /// The feature shown in `item`'s row, or nullptr (a row of another browser).
  const capture::Feature* featureOf(const QTreeWidgetItem* item) const;
  QTreeWidgetItem* item(const QString& name) const { return items_.value(name, nullptr); }
  QTreeWidget* tree() const { return tree_; }
  QLineEdit* search() const { return search_; }
  QLabel* note() const { return note_; }

 signals:
  /// The user asked for `name` to be set to `value` ("execute" for a command).
  void setRequested(QString name, QString value);

 private:
  void rebuild();
  void fill(QTreeWidgetItem* item, const capture::Feature& f);
  void requestSet(const QString& name, const QString& value);
  friend class FeatureValueDelegate;

  QLineEdit* search_ = nullptr;
  QTreeWidget* tree_ = nullptr;
  QLabel* note_ = nullptr;
  FeatureValueDelegate* delegate_ = nullptr;
  std::vector<capture::Feature> features_;
  QHash<QString, QTreeWidgetItem*> items_;
  QHash<QString, int> index_;  // name → position in features_
  bool editable_ = true;
  bool updating_ = false;  // itemChanged from our own writes is not the user's
};

}  // namespace flame::gui
