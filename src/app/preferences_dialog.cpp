#include "app/preferences_dialog.h"

#include <QFileDialog>
#include <QPushButton>

#include "devices/camera.h"
#include "devices/projector.h"
#include "ui_preferences_dialog.h"

namespace sl::app {

namespace {
QString qs(const std::string& s) {
    return QString::fromStdString(s);
}

void selectData(QComboBox* combo, const QString& value) {
    const int i = combo->findData(value);
    if (i >= 0) combo->setCurrentIndex(i);
}
}  // namespace

PreferencesDialog::PreferencesDialog(const AppSettings& current, QWidget* parent)
    : QDialog(parent), ui_(std::make_unique<Ui::PreferencesDialog>()), base_(current) {
    ui_->setupUi(this);

    for (const std::string& name : CodecRegistry::instance().names(false)) {
        const CodecInfo* info = CodecRegistry::instance().find(name);
        ui_->codecCombo->addItem(qs(name), qs(name));
        if (info)
            ui_->codecCombo->setItemData(ui_->codecCombo->count() - 1, qs(info->description),
                                         Qt::ToolTipRole);
    }
    for (const std::string& name : CameraRegistry::instance().names()) {
        const CameraBackend* b = CameraRegistry::instance().find(name);
        ui_->cameraBackendCombo->addItem(
            b && !b->description.empty() ? qs(name + " (" + b->description + ")") : qs(name),
            qs(name));
    }
    for (const std::string& name : ProjectorRegistry::instance().names()) {
        const ProjectorBackend* b = ProjectorRegistry::instance().find(name);
        ui_->projectorBackendCombo->addItem(
            b && !b->description.empty() ? qs(name + " (" + b->description + ")") : qs(name),
            qs(name));
    }

    connect(ui_->codecCombo, qOverload<int>(&QComboBox::currentIndexChanged), this,
            [this](int) { updateDirections(); });
    connect(ui_->cameraBackendCombo, qOverload<int>(&QComboBox::currentIndexChanged), this,
            [this](int) { fillCameraDevices(std::string()); });
    connect(ui_->projectorBackendCombo, qOverload<int>(&QComboBox::currentIndexChanged), this,
            [this](int) { fillProjectorScreens(std::string()); });
    // At least one direction stays checked.
    connect(ui_->horizontalCheck, &QCheckBox::toggled, this, [this](bool on) {
        if (!on && !ui_->verticalCheck->isChecked()) ui_->verticalCheck->setChecked(true);
    });
    connect(ui_->verticalCheck, &QCheckBox::toggled, this, [this](bool on) {
        if (!on && !ui_->horizontalCheck->isChecked()) ui_->horizontalCheck->setChecked(true);
    });
    connect(ui_->softwareTriggerRadio, &QRadioButton::toggled, this,
            [this](bool) { updateTriggerFields(); });
    connect(ui_->folderButton, &QToolButton::clicked, this, [this] {
        const QString dir =
            QFileDialog::getExistingDirectory(this, tr("Output folder"), ui_->folderEdit->text());
        if (!dir.isEmpty()) ui_->folderEdit->setText(dir);
    });
    connect(ui_->buttonBox, &QDialogButtonBox::accepted, this, &QDialog::accept);
    connect(ui_->buttonBox, &QDialogButtonBox::rejected, this, &QDialog::reject);
    connect(ui_->buttonBox->button(QDialogButtonBox::RestoreDefaults), &QPushButton::clicked, this,
            [this] {
                AppSettings d;
                d.outputFolder = defaultOutputFolder();
                setValues(d);
            });
    setValues(current);
}

PreferencesDialog::~PreferencesDialog() = default;

void PreferencesDialog::setValues(const AppSettings& s) {
    selectData(ui_->codecCombo, qs(s.codec));
    ui_->horizontalCheck->setChecked(hasHorizontal(s.direction));
    ui_->verticalCheck->setChecked(hasVertical(s.direction));
    updateDirections();

    selectData(ui_->cameraBackendCombo, qs(s.cameraBackend));
    fillCameraDevices(s.cameraId);
    selectData(ui_->projectorBackendCombo, qs(s.projectorBackend));
    fillProjectorScreens(s.projectorId);

    ui_->shutterSpin->setValue(s.shutterMs);
    ui_->gainSpin->setValue(s.gain);
    ui_->softwareTriggerRadio->setChecked(s.triggerMode == TriggerMode::Software);
    ui_->hardwareTriggerRadio->setChecked(s.triggerMode == TriggerMode::Hardware);
    ui_->delaySpin->setValue(s.triggerDelayMs);
    ui_->shiftSpin->setValue(s.triggerShift);
    ui_->continuousRadio->setChecked(s.continuous);
    ui_->singleRadio->setChecked(!s.continuous);
    ui_->writeFramesCheck->setChecked(s.writeFrames);
    ui_->writeCloudsCheck->setChecked(s.writeClouds);
    ui_->folderEdit->setText(s.outputFolder);
    ui_->projectorDistortionCheck->setChecked(s.correctProjectorDistortion);
    updateTriggerFields();
}

AppSettings PreferencesDialog::result() const {
    AppSettings s = base_;
    if (ui_->codecCombo->currentIndex() >= 0)
        s.codec = ui_->codecCombo->currentData().toString().toStdString();
    const int bits =
        (ui_->horizontalCheck->isChecked() ? 1 : 0) | (ui_->verticalCheck->isChecked() ? 2 : 0);
    s.direction = static_cast<CodecDir>(bits == 0 ? 1 : bits);
    if (ui_->cameraBackendCombo->currentIndex() >= 0)
        s.cameraBackend = ui_->cameraBackendCombo->currentData().toString().toStdString();
    if (ui_->cameraDeviceCombo->currentIndex() >= 0)
        s.cameraId = ui_->cameraDeviceCombo->currentData().toString().toStdString();
    if (ui_->projectorBackendCombo->currentIndex() >= 0)
        s.projectorBackend = ui_->projectorBackendCombo->currentData().toString().toStdString();
    if (ui_->projectorScreenCombo->currentIndex() >= 0)
        s.projectorId = ui_->projectorScreenCombo->currentData().toString().toStdString();
    s.shutterMs = ui_->shutterSpin->value();
    s.gain = ui_->gainSpin->value();
    s.triggerMode =
        ui_->hardwareTriggerRadio->isChecked() ? TriggerMode::Hardware : TriggerMode::Software;
    s.triggerDelayMs = ui_->delaySpin->value();
    s.triggerShift = ui_->shiftSpin->value();
    s.continuous = !ui_->singleRadio->isChecked();
    s.writeFrames = ui_->writeFramesCheck->isChecked();
    s.writeClouds = ui_->writeCloudsCheck->isChecked();
    s.correctProjectorDistortion = ui_->projectorDistortionCheck->isChecked();
    s.outputFolder = ui_->folderEdit->text().trimmed().isEmpty()
                         ? defaultOutputFolder()
                         : ui_->folderEdit->text().trimmed();
    return s;
}

void PreferencesDialog::fillCameraDevices(const std::string& selectId) {
    QComboBox* combo = ui_->cameraDeviceCombo;
    combo->clear();
    const std::string backend = ui_->cameraBackendCombo->currentData().toString().toStdString();
    const CameraBackend* b = CameraRegistry::instance().find(backend);
    if (b && b->enumerate) {
        try {
            for (const CameraInfo& c : b->enumerate())
                combo->addItem(qs(c.label() + " [" + c.id + "]"), qs(c.id));
        } catch (const std::exception& e) {
            combo->setToolTip(tr("Enumeration failed: %1").arg(e.what()));
        }
    }
    if (!selectId.empty() && combo->findData(qs(selectId)) < 0)
        combo->addItem(tr("%1 (not found now)").arg(qs(selectId)), qs(selectId));
    if (!selectId.empty()) selectData(combo, qs(selectId));
}

void PreferencesDialog::fillProjectorScreens(const std::string& selectId) {
    QComboBox* combo = ui_->projectorScreenCombo;
    combo->clear();
    const std::string backend = ui_->projectorBackendCombo->currentData().toString().toStdString();
    const ProjectorBackend* b = ProjectorRegistry::instance().find(backend);
    if (b && b->enumerate) {
        try {
            for (const ProjectorInfo& p : b->enumerate())
                combo->addItem(qs(p.label.empty() ? p.id : p.label + " [" + p.id + "]"), qs(p.id));
        } catch (const std::exception& e) {
            combo->setToolTip(tr("Enumeration failed: %1").arg(e.what()));
        }
    }
    if (!selectId.empty() && combo->findData(qs(selectId)) < 0)
        combo->addItem(tr("%1 (not found now)").arg(qs(selectId)), qs(selectId));
    if (!selectId.empty()) selectData(combo, qs(selectId));
}

void PreferencesDialog::updateDirections() {
    const CodecInfo* info =
        CodecRegistry::instance().find(ui_->codecCombo->currentData().toString().toStdString());
    const int dirs = info ? info->dirs : 3;
    ui_->horizontalCheck->setEnabled((dirs & 1) != 0);
    ui_->verticalCheck->setEnabled((dirs & 2) != 0);
    // Check the allowed box first: the "one stays checked" rule would undo the other order.
    if (!(dirs & 2)) {
        ui_->horizontalCheck->setChecked(true);
        ui_->verticalCheck->setChecked(false);
    }
    if (!(dirs & 1)) {
        ui_->verticalCheck->setChecked(true);
        ui_->horizontalCheck->setChecked(false);
    }
}

void PreferencesDialog::updateTriggerFields() {
    const bool software = !ui_->hardwareTriggerRadio->isChecked();
    ui_->delaySpin->setEnabled(software);
    ui_->shiftSpin->setEnabled(!software);
}

}  // namespace sl::app
