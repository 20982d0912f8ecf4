# Adept (now Omron) Cobra s350 SCARA. SI units throughout: m, rad, s, kg, N, N*m.
# No primary Adept datasheet was at hand: every figure says where it comes from, or "estimate".
name: cobra_s350
description: Adept Cobra s350 SCARA (RRPR), tic-tac-toe cell of the Robotics Practicals report
geometry:
  l1_m: 0.125        # inner link length; robot kinematics catalogue (secondary)
  l2_m: 0.225        # outer link length; robot kinematics catalogue (secondary)
  h2_m: 0.180        # tool-tip height above the table at J3 = 0, tool included; estimate
joints:
  # position limits: J1 +-155 deg, J2 +-145 deg, J3 0..0.200 m, J4 +-360 deg
  # (robot kinematics catalogue, secondary).
  # velocity: 386, 720 deg/s, 1.1 m/s, 1200 deg/s (Cobra s600 public URDFs; assumed equal for s350).
  # acceleration, jerk, effort: estimates (effort: reach the acceleration limits with the rated
  # 2 kg payload on a stretched arm, +20 %).
  J1: {position_min: -2.705260, position_max: 2.705260, velocity: 6.737, acceleration: 50.0, jerk: 2500.0, effort: 30.0}
  J2: {position_min: -2.530727, position_max: 2.530727, velocity: 12.566, acceleration: 100.0, jerk: 5000.0, effort: 18.0}
  J3: {position_min: 0.0, position_max: 0.200, velocity: 1.1, acceleration: 20.0, jerk: 1000.0, effort: 80.0}
  J4: {position_min: -6.283185, position_max: 6.283185, velocity: 20.944, acceleration: 200.0, jerk: 10000.0, effort: 1.5}
inertia:
  # Estimates scaled from a CAD-derived public Cobra s600 URDF by mass and length.
  link1: {mass_kg: 6.0, com_m: 0.060, com_z_m: 0.0, izz_kgm2: 0.0173}   # estimate
  link2: {mass_kg: 3.5, com_m: 0.052, com_z_m: 0.088, izz_kgm2: 0.032}  # estimate
  quill: {mass_kg: 0.15, izz_kgm2: 0.00005}    # mass estimate; Izz estimate (10 mm radius rod)
  tool: {mass_kg: 0.10, izz_kgm2: 0.00003}     # electromagnet; mass estimate; Izz estimate
payload:
  rated_kg: 2.0      # RoboDK robot library (secondary)
  max_kg: 5.0        # RoboDK robot library (secondary)
gravity_m_s2: 9.81
