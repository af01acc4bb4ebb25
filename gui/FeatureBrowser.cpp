// FeatureBrowser: a QTreeWidget of the camera's features, a search field, and editors typed by the feature.
#include "gui/FeatureBrowser.h"

#include <algorithm>
#include <cmath>
#include <functional>

#include <QComboBox>
#include <QDoubleSpinBox>
#include <QFont>
#include <QHeaderView>
#include <QLabel>
#include <QLineEdit>
#include <QLocale>
#include <QStyledItemDelegate>
#include <QTreeWidget>
#include <QVBoxLayout>

namespace flame::gui {

using capture::Feature;
using capture::FeatureType;

namespace {

QString q(const std::string& s) { return QString::fromStdString(s); }

QString number(double v) { return QString::number(v, 'g', 12); }

QString rangeText(const Feature& f) {
  if (f.type == FeatureType::Enumeration) {
    QStringList entries;
    for (const auto& e : f.entries) entries << q(e);
    return "{" + entries.join(", ") + "}";
  }
  if (f.type != FeatureType::Integer && f.type != FeatureType::Float) return {};
  if (!f.min && !f.max) return {};
  QString text = QString("[%1, %2]").arg(f.min ? number(*f.min) : "…", f.max ? number(*f.max) : "…");
  if (f.increment && *f.increment != 1.0) text += " step " + number(*f.increment);
  return text;
}

QString valueText(const Feature& f) {
  if (f.type == FeatureType::Category) return {};
  if (f.type == FeatureType::Command) return f.writable() && f.available ? "(double-click to execute)" : "(command)";
  if (f.type == FeatureType::Boolean) return {};  // the check box says it
  if (!f.readable()) return "(write-only)";
  return q(f.value);
}

bool editableFeature(const Feature& f) { return f.writable() && f.available && f.type != FeatureType::Category; }

}  // namespace

/// The Value column's editors, typed by the feature; a commit becomes a request, never a write into
/// the model (the value shown is the one the source reads back).
class FeatureValueDelegate : public QStyledItemDelegate {
 public:
  explicit FeatureValueDelegate(FeatureBrowser* browser) : QStyledItemDelegate(browser), browser_(browser) {}

  QWidget* createEditor(QWidget* parent, const QStyleOptionViewItem&, const QModelIndex& index) const override {
    const Feature* f = feature(index);
    if (f == nullptr || index.column() != FeatureBrowser::Value || !browser_->editable_ || !editableFeature(*f))
      return nullptr;
    switch (f->type) {
      case FeatureType::Integer:
      case FeatureType::Float: {
        auto* box = new QDoubleSpinBox(parent);
        box->setObjectName("featureEditor");
        box->setLocale(QLocale::c());
        // Any number: the source checks the range (it may have moved with another feature) and
        // refuses out-of-range values with a message, instead of the box clamping them silently.
        box->setRange(-9.0e15, 9.0e15);
        int decimals = 0;
        if (f->type == FeatureType::Float) {
          decimals = 3;
          if (f->increment && *f->increment > 0)
            decimals = std::clamp(static_cast<int>(std::ceil(-std::log10(*f->increment))), 0, 6);
        }
        box->setDecimals(decimals);
        box->setSingleStep(f->increment && *f->increment > 0 ? *f->increment : 1.0);
        return box;
      }
      case FeatureType::Enumeration: {
        auto* box = new QComboBox(parent);
        box->setObjectName("featureEditor");
        for (const auto& e : f->entries) box->addItem(q(e));
        return box;
      }
      case FeatureType::String: {
        auto* line = new QLineEdit(parent);
        line->setObjectName("featureEditor");
        return line;
      }
      default:
        return nullptr;  // booleans are check boxes, commands execute on double-click
    }
  }

  void setEditorData(QWidget* editor, const QModelIndex& index) const override {
    const Feature* f = feature(index);
    if (f == nullptr) return;
    // Filled once, as it opens: the view calls this again whenever the item changes, and the tree
    // is read again after every write, so a refresh landing while the user types would put the
    // old value back in the editor (and Return would then set nothing).
    if (editor->property("flameFilled").toBool()) return;
    editor->setProperty("flameFilled", true);
    if (auto* box = qobject_cast<QDoubleSpinBox*>(editor)) {
      box->setValue(std::strtod(f->value.c_str(), nullptr));
    } else if (auto* combo = qobject_cast<QComboBox*>(editor)) {
      if (combo->findText(q(f->value)) < 0) combo->addItem(q(f->value));
      combo->setCurrentText(q(f->value));
    } else if (auto* line = qobject_cast<QLineEdit*>(editor)) {
      line->setText(q(f->value));
    }
  }

  void setModelData(QWidget* editor, QAbstractItemModel*, const QModelIndex& index) const override {
    const Feature* f = feature(index);
    if (f == nullptr) return;
    QString value;
    if (auto* box = qobject_cast<QDoubleSpinBox*>(editor)) {
      box->interpretText();
      const double v = box->value();
      if (f->readable() && !f->value.empty() && v == std::strtod(f->value.c_str(), nullptr)) return;  // unchanged
      value = f->type == FeatureType::Integer ? QString::number(std::llround(v)) : number(v);
    } else if (auto* combo = qobject_cast<QComboBox*>(editor)) {
      value = combo->currentText();
      if (value == q(f->value)) return;
    } else if (auto* line = qobject_cast<QLineEdit*>(editor)) {
      value = line->text();
      if (value == q(f->value)) return;
    } else {
      return;
    }
    browser_->requestSet(q(f->name), value);
  }

 private:
  const Feature* feature(const QModelIndex& index) const {
    auto* item = browser_->tree_->itemFromIndex(index);
    return item != nullptr ? browser_->featureOf(item) : nullptr;
  }

  FeatureBrowser* browser_;
};

FeatureBrowser::FeatureBrowser(QWidget* parent) : QWidget(parent) {
  auto* layout = new QVBoxLayout(this);
  layout->setContentsMargins(0, 0, 0, 0);
  search_ = new QLineEdit;
  search_->setObjectName("featureSearch");
  search_->setPlaceholderText("Search features (name or display name)");
  search_->setClearButtonEnabled(true);
  layout->addWidget(search_);
  tree_ = new QTreeWidget;
  tree_->setObjectName("featureTree");
  tree_->setColumnCount(ColumnCount);
  tree_->setHeaderLabels({"Name", "Display name", "Value", "Unit", "Range", "Access"});
  tree_->setEditTriggers(QAbstractItemView::DoubleClicked | QAbstractItemView::EditKeyPressed);
  delegate_ = new FeatureValueDelegate(this);
  tree_->setItemDelegateForColumn(Value, delegate_);
  tree_->setUniformRowHeights(true);
  tree_->setAlternatingRowColors(true);
  layout->addWidget(tree_, 1);
  note_ = new QLabel("No source open");
  note_->setObjectName("featureNote");
  note_->setWordWrap(true);
  layout->addWidget(note_);

  connect(search_, &QLineEdit::textChanged, this, &FeatureBrowser::setFilter);
  connect(tree_, &QTreeWidget::itemChanged, this, [this](QTreeWidgetItem* item, int column) {
    if (updating_ || column != Value) return;
    const Feature* f = featureOf(item);
    if (f == nullptr || f->type != FeatureType::Boolean) return;
    const QString wanted = item->checkState(Value) == Qt::Checked ? "true" : "false";
    if (wanted != q(f->value)) requestSet(q(f->name), wanted);
  });
  connect(tree_, &QTreeWidget::itemDoubleClicked, this, [this](QTreeWidgetItem* item, int column) {
    const Feature* f = featureOf(item);
    if (column == Value && f != nullptr && f->type == FeatureType::Command && editable_ && editableFeature(*f))
      requestSet(q(f->name), "execute");
  });
}

FeatureBrowser::~FeatureBrowser() {
  // An editor open now would commit on losing focus while the tree goes: after this object.
  tree_->setItemDelegateForColumn(Value, nullptr);
  delete delegate_;
}

const Feature* FeatureBrowser::featureOf(const QTreeWidgetItem* item) const {
  if (item == nullptr) return nullptr;
  const auto it = index_.find(item->data(Name, Qt::UserRole).toString());
  return it == index_.end() || items_.value(it.key()) != item ? nullptr : &features_[static_cast<std::size_t>(*it)];
}

void FeatureBrowser::setFeatures(std::vector<Feature> tree) {
  bool same = tree.size() == features_.size();
  for (std::size_t i = 0; same && i < tree.size(); ++i)
    same = tree[i].name == features_[i].name && tree[i].depth == features_[i].depth;
  features_ = std::move(tree);
  note_->setText(features_.empty() ? "The source lists no features" : QString("%1 features").arg(features_.size()));
  if (!same) {
    rebuild();
    return;
  }
  updating_ = true;
  for (const Feature& f : features_)
    if (QTreeWidgetItem* it = items_.value(q(f.name))) fill(it, f);
  updating_ = false;
}

void FeatureBrowser::clear(const QString& why) {
  features_.clear();
  rebuild();
  note_->setText(why);
}

void FeatureBrowser::rebuild() {
  updating_ = true;
  tree_->clear();
  items_.clear();
  index_.clear();
  std::vector<QTreeWidgetItem*> parents;  // the open category at each depth
  for (std::size_t i = 0; i < features_.size(); ++i) {
    const Feature& f = features_[i];
    const auto depth = static_cast<std::size_t>(std::max(0, f.depth));
    if (parents.size() > depth) parents.resize(depth);
    QTreeWidgetItem* item = parents.empty() ? new QTreeWidgetItem(tree_) : new QTreeWidgetItem(parents.back());
    item->setData(Name, Qt::UserRole, q(f.name));
    items_.insert(q(f.name), item);
    index_.insert(q(f.name), static_cast<int>(i));
    fill(item, f);
    if (f.type == FeatureType::Category) {
      parents.resize(depth);
      parents.push_back(item);
    }
  }
  tree_->expandAll();
  for (int c = 0; c < ColumnCount; ++c) {
    tree_->resizeColumnToContents(c);
    // Long names and display names are cut (the tooltip has the description), so the value stays near.
    if (c == Name || c == DisplayName) tree_->setColumnWidth(c, std::min(tree_->columnWidth(c), 180));
  }
  updating_ = false;
  setFilter(search_->text());
}

void FeatureBrowser::fill(QTreeWidgetItem* item, const Feature& f) {
  item->setText(Name, q(f.name));
  item->setText(DisplayName, q(f.displayName));
  item->setText(Value, valueText(f));
  item->setText(Unit, q(f.unit));
  item->setText(Range, rangeText(f));
  item->setText(Access, f.type == FeatureType::Category
                            ? QString()
                            : q(capture::featureAccessName(f.access)) + (f.available ? "" : " (locked)"));
  const QString tip = q(f.description.empty() ? f.displayName : f.description);
  for (int c = 0; c < ColumnCount; ++c) item->setToolTip(c, tip);
  QFont font = item->font(Name);
  font.setBold(f.type == FeatureType::Category);
  font.setItalic(false);
  for (int c = 0; c < ColumnCount; ++c) item->setFont(c, font);
  Qt::ItemFlags flags = Qt::ItemIsSelectable | (f.available ? Qt::ItemIsEnabled : Qt::NoItemFlags);
  const bool canEdit = editable_ && editableFeature(f);
  if (f.type == FeatureType::Boolean) {
    item->setCheckState(Value, f.value == "true" ? Qt::Checked : Qt::Unchecked);
    if (canEdit) flags |= Qt::ItemIsUserCheckable;
  } else if (canEdit && f.type != FeatureType::Command) {
    flags |= Qt::ItemIsEditable;
  }
  item->setFlags(flags);
}

void FeatureBrowser::requestSet(const QString& name, const QString& value) {
  if (QTreeWidgetItem* it = item(name)) {
    updating_ = true;  // the font change is itemChanged too, and must not ask again
    QFont font = it->font(Value);
    font.setItalic(true);
    it->setFont(Value, font);
    it->setToolTip(Value, "setting to " + value + "…");
    updating_ = false;
  }
  emit setRequested(name, value);
}

void FeatureBrowser::setResult(const QString& name, bool ok, const QString& valueOrError) {
  const auto at = index_.find(name);
  if (at == index_.end()) return;
  Feature& f = features_[static_cast<std::size_t>(*at)];
  if (ok) f.value = valueOrError.toStdString();
  updating_ = true;
  if (QTreeWidgetItem* it = item(name)) fill(it, f);  // the value read back, or the old one again
  updating_ = false;
}

void FeatureBrowser::setEditable(bool on) {
  if (on == editable_) return;
  editable_ = on;
  updating_ = true;
  for (const Feature& f : features_)
    if (QTreeWidgetItem* it = items_.value(q(f.name))) fill(it, f);
  updating_ = false;
}

void FeatureBrowser::setFilter(const QString& text) {
  const QString needle = text.trimmed();
  if (search_->text().trimmed() != needle) {
    const QSignalBlocker block(search_);
    search_->setText(text);
  }
  // Depth first from the end: a category is shown when anything under it is.
  std::function<bool(QTreeWidgetItem*)> apply = [&](QTreeWidgetItem* item) {
    const Feature* f = featureOf(item);
    bool shown = false;
    for (int i = 0; i < item->childCount(); ++i) shown = apply(item->child(i)) || shown;
    if (f != nullptr && f->type != FeatureType::Category)
      shown = needle.isEmpty() || q(f->name).contains(needle, Qt::CaseInsensitive) ||
              q(f->displayName).contains(needle, Qt::CaseInsensitive);
    else if (needle.isEmpty())
      shown = true;
    item->setHidden(!shown);
    return shown;
  };
  for (int i = 0; i < tree_->topLevelItemCount(); ++i) apply(tree_->topLevelItem(i));
  if (!needle.isEmpty()) tree_->expandAll();
}

}  // namespace flame::gui
