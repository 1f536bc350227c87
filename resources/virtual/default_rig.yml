%YAML:1.0
---
# SLStudio default virtual rig. The geometry (camera 1280x1024, projector 1280x800,
# ~160 mm baseline, axes converging at ~560 mm) is in default_calibration.xml; this file
# holds what a calibration does not describe. See docs/virtual-scanner.md.
calibration: "default_calibration.xml"
camera:
   exposure_ms: 16.666
   gain_db: 0.
   # DN per ms for a white (albedo 1) surface under full projector white at the falloff reference distance
   responsivity: 12.5
   electrons_per_dn: 40.
   read_noise_dn: 0.7
   black_level_dn: 3.
   defocus_sigma_px: 0.
projector:
   gamma: 1.
   black_level: 0.01
   brightness: 1.
   falloff_reference_mm: 600.
ambient: 0.03
noise: 1
seed: 1
