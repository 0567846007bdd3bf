# Bundled example for vacfix: screws on the casing's boss tops, mesh frame, mm.
# mass_kg is what the paper's Table I implies (every 3P row sums to m*g + 18 N).
mass_kg: 1.19
screws:
- id: '0'
  position:
  - -85.0
  - 50.0
  - 64.0
  axis:
  - 0.0
  - 0.0
  - -1.0
  torque: 0.0
- id: '1'
  position:
  - -45.0
  - 20.0
  - 64.0
  axis:
  - 0.0
  - 0.0
  - -1.0
  torque: 0.0
- id: '2'
  position:
  - -45.0
  - -20.0
  - 64.0
  axis:
  - 0.0
  - 0.0
  - -1.0
  torque: 0.0
- id: '3'
  position:
  - 0.0
  - 45.0
  - 64.0
  axis:
  - 0.0
  - 0.0
  - -1.0
  torque: 0.0
- id: '4'
  position:
  - 85.0
  - -50.0
  - 64.0
  axis:
  - 0.0
  - 0.0
  - -1.0
  torque: 0.0
- id: '5'
  position:
  - 0.0
  - 0.0
  - 64.0
  axis:
  - 0.0
  - 0.0
  - -1.0
  torque: 0.0
- id: '6'
  position:
  - 45.0
  - 20.0
  - 64.0
  axis:
  - 0.0
  - 0.0
  - -1.0
  torque: 0.0
- id: '7'
  position:
  - 45.0
  - -20.0
  - 64.0
  axis:
  - 0.0
  - 0.0
  - -1.0
  torque: 0.0
- id: '8'
  position:
  - 0.0
  - -45.0
  - 64.0
  axis:
  - 0.0
  - 0.0
  - -1.0
  torque: 0.0
