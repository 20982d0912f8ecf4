# A 5x5 grid cell for the sort-growth benchmark (docs/sequencing.md), derived from tictactoe.yaml.
# SI units: m, rad, s, kg, m/s^2.
# Reach: every slot and circle is reachable by the Cobra s350 (cobra_s350.yaml) in the
# lefty configuration; the 13-slot rows (420 mm) pass on either side of the robot, which is
# rotated by -50 deg; the grid pitch is reduced to 40 mm, the grid beyond the rows (J2 >= 29 deg).
# Cell frame: origin at player 1's first pawn s1,1; x along player 1's storage row;
# y towards player 2's first pawn; z up from the table.
name: grid5x5
base: {x_m: 0.21, y_m: 0.2, yaw_rad: -0.8727}   # robot base between the storage rows (checked: Workcell.build)
arm: lefty             # lefty = J2 > 0, righty = J2 < 0 (V+ LEFTY/RIGHTY)
storage:
  slots: 13            # pawns per player: ceil(5*5/2)
  pitch_m: 0.035       # report §2.1
  rows:                # first slot s<p>,1 of each player; slot k at x + pitch*(k-1)
    "1": {x_m: 0.0, y_m: 0.0}      # report §2.3: origin of the frame
    "2": {x_m: 0.0, y_m: 0.4}    # rows on either side of the robot
grid:
  size: 5              # 5x5 circles
  pitch_m: 0.04       # reduced from 0.050 for reach
  x0_m: 0.38          # the grid beyond the end of the storage rows
  y0_m: 0.12          # centred between the rows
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
start: c13             # start pose: above this location at clearance height
