# Adept (now Omron) Cobra s600 SCARA: a second robot, from its config alone. SI units.
name: cobra_s600
description: Adept Cobra s600 SCARA (RRPR)
geometry:
  l1_m: 0.325        # robot kinematics catalogue (secondary)
  l2_m: 0.275        # robot kinematics catalogue (secondary)
  h2_m: 0.190        # tool-tip height above the table at J3 = 0; estimate
joints:
  # position limits: J1 +-105 deg, J2 +-150 deg, J3 0..0.210 m, J4 +-360 deg (catalogue, secondary)
  # velocity: Cobra s600 public URDFs; acceleration, jerk, effort: estimates (as the s350, scaled).
  J1: {position_min: -1.832596, position_max: 1.832596, velocity: 6.737, acceleration: 40.0, jerk: 2000.0, effort: 60.0}
  J2: {position_min: -2.617994, position_max: 2.617994, velocity: 12.566, acceleration: 80.0, jerk: 4000.0, effort: 30.0}
  J3: {position_min: 0.0, position_max: 0.210, velocity: 1.1, acceleration: 20.0, jerk: 1000.0, effort: 80.0}
  J4: {position_min: -6.283185, position_max: 6.283185, velocity: 20.944, acceleration: 200.0, jerk: 10000.0, effort: 1.5}
inertia:
  # Estimates from a CAD-derived public Cobra s600 URDF.
  link1: {mass_kg: 10.0, com_m: 0.160, com_z_m: 0.0, izz_kgm2: 0.12}   # estimate
  link2: {mass_kg: 5.0, com_m: 0.120, com_z_m: 0.090, izz_kgm2: 0.06}  # estimate
  quill: {mass_kg: 0.20, izz_kgm2: 0.00007}   # estimate
  tool: {mass_kg: 0.10, izz_kgm2: 0.00003}    # estimate
payload:
  rated_kg: 2.0      # RoboDK robot library (secondary)
  max_kg: 5.5        # RoboDK robot library (secondary)
gravity_m_s2: 9.81
