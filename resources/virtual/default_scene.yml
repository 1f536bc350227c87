%YAML:1.0
---
# SLStudio default virtual scene: a ribbed vase, a ball, a box and a small cylinder on a
# table in front of a wall. Positions in the camera frame (x right, y down, z forward), mm.
# rotation_deg is an axis-angle (Rodrigues) vector in degrees. See docs/virtual-scanner.md.
surfaces:
   - { name: wall, type: plane, position: [ 0., -40., 720. ], normal: [ 0.08, -0.03, -1. ],
       size: [ 1000., 800. ], albedo: { type: uniform, value: 0.6 } }
   - { name: table, type: plane, position: [ 0., 90., 580. ], normal: [ 0., -1., 0. ],
       size: [ 700., 420. ],
       albedo: { type: checkerboard, rows: 13, cols: 22, spacing: 30., dark: 0.35, light: 0.5 } }
   - { name: vase, type: mesh, file: "default_object.ply", scale: 1.,
       position: [ 10., 90., 575. ], rotation_deg: [ 90., 0., 0. ],
       albedo: { type: uniform, value: 0.75 } }
   - { name: ball, type: sphere, position: [ -125., 40., 545. ], radius: 50.,
       albedo: { type: uniform, value: 0.8 } }
   - { name: box, type: box, position: [ 135., 60., 610. ], rotation_deg: [ 0., 25., 0. ],
       size: [ 70., 60., 70. ], albedo: { type: uniform, value: 0.65 } }
   - { name: peg, type: cylinder, position: [ 75., 55., 480. ], rotation_deg: [ 90., 0., 0. ],
       radius: 18., height: 70., albedo: { type: uniform, value: 0.7 } }
