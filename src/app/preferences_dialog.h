// The Preferences dialog: codec and direction (every registered codec), camera backend and
// device, projector backend and screen (both enumerated through the device registries),
// trigger, exposure, acquisition mode and writing to disk. It edits an AppSettings value;
// the main window stores the result in the one settings store.
#pragma once

#include <QDialog>
#include <memory>

#include "app/app_settings.h"

namespace Ui {
class PreferencesDialog;
}

namespace sl::app {

class PreferencesDialog : public QDialog {
    Q_OBJECT
  public:
    explicit PreferencesDialog(const AppSettings& current, QWidget* parent = nullptr);
    ~PreferencesDialog() override;

    // The settings as edited (keys the dialog does not show keep their current values).
    AppSettings result() const;
    void setValues(const AppSettings& s);

  private:
    void fillCameraDevices(const std::string& selectId);
    void fillProjectorScreens(const std::string& selectId);
    void updateDirections();
    void updateTriggerFields();

    std::unique_ptr<Ui::PreferencesDialog> ui_;
    AppSettings base_;
};

}  // namespace sl::app
