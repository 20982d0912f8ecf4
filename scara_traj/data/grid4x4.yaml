# A 4x4 grid cell for the sort-growth benchmark (docs/sequencing.md), derived from tictactoe.yaml.
# SI units: m, rad, s, kg, m/s^2.
# Reach: every slot and circle is reachable by the Cobra s350 (cobra_s350.yaml) in the
# lefty configuration with the report's pitches; the 8-slot rows (245 mm) do not fit beside
# the robot as in tictactoe.yaml, so the robot stands between the rows near their far end,
# rotated by +60 deg, with the grid between the rows on the other side (J2 >= 19 deg).
# Cell frame: origin at player 1's first pawn s1,1; x along player 1's storage row;
# y towards player 2's first pawn; z up from the table.
name: grid4x4
base: {x_m: 0.2625, y_m: 0.2, yaw_rad: 1.0472}   # robot base between the storage rows (checked: Workcell.build)
arm: lefty             # lefty = J2 > 0, righty = J2 < 0 (V+ LEFTY/RIGHTY)
storage:
  slots: 8            # pawns per player: ceil(4*4/2)
  pitch_m: 0.035       # report §2.1
  rows:                # first slot s<p>,1 of each player; slot k at x + pitch*(k-1)
    "1": {x_m: 0.0, y_m: 0.0}      # report §2.3: origin of the frame
    "2": {x_m: 0.0, y_m: 0.4}    # rows on either side of the robot
grid:
  size: 4              # 4x4 circles
  pitch_m: 0.05       # report §2.1
  x0_m: -0.0675          # the grid between the rows, the robot beside it
  y0_m: 0.125          # centred between the rows
pawn:
  height_m: 0.008      # estimate; picked at its top
  radius_m: 0.010      # estimate (20 mm pawn in a 35 mm pitch)
  mass_kg: 0.020       # estimate
clearance_m: 0.020     # report: DEPART 20 (mm above the pick height)
pawn_gap_m: 0.005      # a carried pawn passes at least this far above every other pawn; docs/models.md
vertical_drift_m: 0.0005   # below clearance the tool moves vertically only (x/y drift bound)
magnet:
  output: 97           # report: SIGNAL 97 on, SIGNAL -97 off
  dwell_s: 0.05        # tool at rest at the pawn while the magnet switches; estimate
retention_accel_m_s2: 12.0   # max horizontal tool acceleration while carrying; estimate
settle_s: 0.0          # V+ settling wait at each BREAK of the seed strategy (docs/models.md)
start: c6             # start pose: above this location at clearance height
