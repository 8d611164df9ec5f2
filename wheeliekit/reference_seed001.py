"""Numbers printed by seed 001 (dissertation), for comparison only; never an input to a computation except where a plant named 'thesis-linear' is explicitly the printed model.

Source: J. M. Serafin, "Modelagem, análise e controle de um protótipo de cadeira de rodas
auto-equilibrista", master's dissertation, UFSC, 2019.  Line numbers refer to the plain-text
transcription of it the project was built from.

Conventions
-----------
* Every entry is a dict with at least "value", "unit" and "where".  Optional keys:
  "note" (what the matrix multiplies, oddities), "printed_factor", "columns".
* Decimal commas of the text are written as decimal points.  Printed rounding is
  kept; nothing here was recomputed.
* When "value" is a dict of quantities with different units, "unit" is a dict with
  the same keys.
* Printed "-" (no value) is stored as None.
* Mode names: "Freerun", "Indoor", "Joystick".  Controllers: "PI", "LQR", "MD"
  (MD = modos deslizantes = sliding mode).
* State order of the linear model (eq 4.62): x = [v, omega, theta3_dot, theta3],
  u = [Va1, Va2] (Va1 = right motor, Va2 = left motor, Table 5.1 lines 2057-2058).
"""

import numpy as np

# ---------------------------------------------------------------------------
# Chapter 3 - prototype description
# ---------------------------------------------------------------------------

PROTOTYPE_DIMENSIONS = {
    "value": {
        "width": 740.0,
        "length": 700.0,
        "height": 1050.0,
        "footrest_height_above_ground": 207.0,
        "seat_width": 420.0,
        "seat_length": 460.0,
    },
    "unit": "mm",
    "where": "sec 3.1, lines 1349 (740 x 700 x 1050, footrest 207) and 1351 (seat 420 x 460)",
}

PROTOTYPE_WHEEL_RIM = {
    "value": 26.0,
    "unit": "inch (bicycle wheel, 'aro de 26\"')",
    "where": "sec 3.1, line 1349",
}

PROTOTYPE_MASSES = {
    "value": {
        "chassis": 9.0,
        "motor_each": 5.32,
        "n_motors": 2.0,
        "batteries_total_two": 14.0,
        "wheel_each": 2.0,
        "total_prototype": 45.0,
    },
    "unit": {
        "chassis": "kg (printed 'cerca de 9 kg')",
        "motor_each": "kg",
        "n_motors": "-",
        "batteries_total_two": "kg (both batteries together)",
        "wheel_each": "kg (printed 'cerca de 2 kg')",
        "total_prototype": "kg (printed 'aproximadamente 45 kg', includes wheels, electrics and finishing)",
    },
    "where": "sec 3.1, line 1357",
    "note": (
        "Table 4.1 (line 1831) uses m3 = 45 kg for the 'prototype' body while also listing "
        "m1 = m2 = 2 kg wheels; sec 3.1 says the 45 kg total already includes the wheels."
    ),
}

PROTOTYPE_TRANSMISSION = {
    "value": {
        "pinion_teeth": 11.0,
        "crown_teeth": 24.0,
        "gearbox_ratio": 6.67,
        "total_ratio": 14.55,
        "belt_ratio_eq_7_3": 2.182,
    },
    "unit": {
        "pinion_teeth": "teeth (on the motor)",
        "crown_teeth": "teeth (on the wheel)",
        "gearbox_ratio": "- (printed '1:6,67'; stored 6.67)",
        "total_ratio": "- (printed '1:14,55'; stored 14.55)",
        "belt_ratio_eq_7_3": "- (motor-to-wheel belt ratio without gearbox, divisor in eq 7.3)",
    },
    "where": "sec 3.1, line 1395 (11/24 teeth, 1:6,67, 1:14,55); line 1452 repeats 1:14,55; eq 7.3, lines 2833-2835 (2,182)",
    "note": "Table 4.1 (line 1838) prints R_t = 1:14.54, not 1:14.55 as in sec 3.1.",
}

PROTOTYPE_ELECTRICAL = {
    "value": {
        "battery_voltage_each": 12.0,
        "battery_capacity_each": 24.0,
        "n_batteries_series": 2.0,
        "bus_voltage": 24.0,
        "motor_rated_voltage": 24.0,
        "motor_power_text": 450.0,
        "motor_power_table_3_1": 500.0,
        "motor_nominal_torque": 1.45,
        "motor_peak_current": 24.0,
        "total_nominal_torque_after_transmission": 21.1,
        "driver_supply_min": 5.0,
        "driver_supply_max": 45.0,
        "driver_continuous_current_max": 43.0,
        "driver_peak_current": 60.0,
        "encoder_pulses_per_rev": 100.0,
        "encoder_counts_per_rev_quadrature": 400.0,
        "mcu_clock": 84.0,
        "mcu_flash": 512.0,
        "imu_i2c_clock": 400.0,
        "pwm_resolution_bits": 8.0,
    },
    "unit": {
        "battery_voltage_each": "V",
        "battery_capacity_each": "Ah",
        "n_batteries_series": "-",
        "bus_voltage": "V",
        "motor_rated_voltage": "V",
        "motor_power_text": "W",
        "motor_power_table_3_1": "W",
        "motor_nominal_torque": "N m",
        "motor_peak_current": "A",
        "total_nominal_torque_after_transmission": "N m",
        "driver_supply_min": "V dc",
        "driver_supply_max": "V dc",
        "driver_continuous_current_max": "A",
        "driver_peak_current": "A",
        "encoder_pulses_per_rev": "pulses per revolution (per encoder)",
        "encoder_counts_per_rev_quadrature": "counts per revolution (x4 quadrature)",
        "mcu_clock": "MHz (Arduino Due)",
        "mcu_flash": "kB",
        "imu_i2c_clock": "kHz (MPU-6050)",
        "pwm_resolution_bits": "bit (0..255)",
    },
    "where": (
        "sec 3.2: line 1401 (2 x 12 V 24 Ah in series = 24 V), Table 3.1 lines 1424-1425, "
        "line 1407 (I2C 400 kHz), line 1432 (100 pulses), lines 1444-1446 (Due 84 MHz 512 kB; "
        "BTS7960 5-45 Vdc, 43 A / 60 A), line 1452 (motor 24 V 450 W, 1.45 N m, 24 A, 21.1 N m); "
        "sec 7.1 line 2813 (400 pulses/rev), line 2845 (PWM 8 bit)"
    ),
    "note": (
        "Motor power: text line 1452 says 450 W, Table 3.1 line 1424 says 'Motor DC 24V 500W'. "
        "Line 1432 sentence is cut off after '100 pulsos'."
    ),
}

# ---------------------------------------------------------------------------
# Table 4.1 - system parameters (lines 1826-1842)
# ---------------------------------------------------------------------------

TABLE_4_1_M1 = {"value": 2.0, "unit": "kg", "where": "Table 4.1, line 1829", "note": "Massa roda direita (right wheel)"}
TABLE_4_1_M2 = {"value": 2.0, "unit": "kg", "where": "Table 4.1, line 1830", "note": "Massa roda esquerda (left wheel)"}
TABLE_4_1_M3 = {"value": 45.0, "unit": "kg", "where": "Table 4.1, line 1831", "note": "Massa do protótipo (prototype body)"}
TABLE_4_1_M4 = {"value": 80.0, "unit": "kg", "where": "Table 4.1, line 1832", "note": "Massa do usuário (user)"}
TABLE_4_1_L3 = {"value": 0.2, "unit": "m", "where": "Table 4.1, line 1833", "note": "distance prototype CM to origin"}
TABLE_4_1_L4 = {"value": 0.35, "unit": "m", "where": "Table 4.1, line 1834", "note": "distance user CM to prototype CM"}
TABLE_4_1_G = {"value": 9.8, "unit": "m/s^2", "where": "Table 4.1, line 1835"}
TABLE_4_1_R_WHEEL = {"value": 0.32, "unit": "m", "where": "Table 4.1, line 1836", "note": "wheel radius r"}
TABLE_4_1_D = {"value": 0.3, "unit": "m", "where": "Table 4.1, line 1837", "note": "distance wheels to axle centre d"}
TABLE_4_1_RT = {
    "value": 14.54,
    "unit": "- (printed as ratio '1:14.54'; stored 14.54)",
    "where": "Table 4.1, line 1838",
    "note": "sec 3.1 (line 1395) and line 1452 print the total ratio as 1:14,55.",
}
TABLE_4_1_KE = {
    "value": 0.35,
    "unit": "printed '-' in Table 4.1; list of symbols (line 310) gives Vs/rad",
    "where": "Table 4.1, line 1839",
    "note": "back-emf constant k_e",
}
TABLE_4_1_KM = {
    "value": 0.35,
    "unit": "printed '-' in Table 4.1; list of symbols (line 311) gives Nm/A",
    "where": "Table 4.1, line 1840",
    "note": "torque constant k_m",
}
TABLE_4_1_R_ARMATURE = {"value": 4.1, "unit": "ohm", "where": "Table 4.1, line 1841"}
TABLE_4_1_L_INDUCTANCE = {
    "value": 0.0019,
    "unit": "H",
    "where": "Table 4.1, line 1842",
    "note": "symbol printed as lower-case 'l' in the table (L in eq 4.39 and list of symbols line 330)",
}

# ---------------------------------------------------------------------------
# Chapter 4 - linear model and analysis
# ---------------------------------------------------------------------------

STATE_ORDER_EQ_4_62 = {
    "value": {"x": ["v", "omega", "theta3_dot", "theta3"], "u": ["Va1", "Va2"]},
    "unit": "v m/s, omega rad/s, theta3_dot rad/s, theta3 rad, Va V",
    "where": "eq 4.62, line 1814",
}

A_EQ_4_63 = {
    "value": np.array([
        [-9.32, -0.04, 0.0, -48.38],
        [-0.79, -23.18, 0.02, -3.84],
        [20.5, 0.08, 0.0, 118.54],
        [0.0, 0.0, 1.0, 0.0],
    ]),
    "unit": "SI (1/s, m/s^2 per rad, ...)",
    "where": "eq 4.63, line 1824",
    "note": "4x4, multiplies x = [v, omega, theta3_dot, theta3] (eq 4.62). Linearised about the zero state.",
}

B_EQ_4_63 = {
    "value": np.array([
        [0.3, 0.29],
        [2.45, -2.4],
        [-0.65, -0.63],
        [0.0, 0.0],
    ]),
    "unit": "per V",
    "where": "eq 4.63, line 1824",
    "note": "4x2, multiplies u = [Va1, Va2].",
}

CONTROLLABILITY_EQ_4_64 = {
    "value": np.array([
        [0.0, 0.0, -0.2, -0.2, 5.2, 4.5, -76.3, -56.8],
        [0.2, -0.2, -5.7, 5.6, 132.7, -128.4, -3081.7, 2972.1],
        [-0.1, -0.1, 0.6, 0.5, -12.4, -10.8, 175.1, 135.1],
        [0.0, 0.0, -0.1, -0.1, 0.6, 0.5, -12.4, -10.8],
    ]),
    "printed_factor": 1e-3,
    "unit": "- (matrix as printed; the printed factor '* 10^-3' is NOT applied to value)",
    "where": "eq 4.64, line 1848 (rank 4 stated on line 1850)",
    "note": (
        "4x8 = [B AB A^2B A^3B] (eq 2.38). ODD: with the printed factor 10^-3 the first two "
        "columns (which should equal B of eq 4.63, e.g. B[1,0] = 2.45) would be ~2e-4. The "
        "printed entries look like the matrix divided by 10 (factor 10^1, not 10^-3); row 2 "
        "matches A,B of eq 4.63 that way, rows 1 and 3 deviate by ~10-30 % (e.g. col 7: "
        "-76.3 and 175.1). Transcribed as printed."
    ),
}

TF_POLES_EQ_4_66_73 = {
    "value": np.array([-23.186, -15.613, -0.864, 7.814]),
    "unit": "rad/s (roots of the common denominator)",
    "where": "eqs 4.66-4.73, lines 1858-1872; unstable pole 7,814 restated on line 1876",
    "note": (
        "Denominator (s+23,186)(s+15,613)(s+0,864)(s-7,814), common to all G_ij (G = states / "
        "[Va1, Va2], no output matrix). No static gains printed. ODD: eigenvalues of the printed "
        "(rounded) A of eq 4.63 are about -23.19, -16.20, -0.90, +7.78, not -15.613/-0.864/7.814; "
        "line 1880 writes the poles with decimal points (-0.864 and 7.814)."
    ),
}

TF_ZEROS_EQ_4_66_73 = {
    "value": {
        "G11": np.array([-22.837, -3.48, 3.493]),
        "G12": np.array([-23.53, -3.496, 3.483]),
        "G21": np.array([-15.517, -0.863, 7.8]),
        "G22": np.array([-15.716, -0.865, 7.828]),
        "G31": np.array([0.0, 0.0, -22.864]),
        "G32": np.array([0.0, 0.0, -22.5]),
        "G41": np.array([0.0, -22.864]),
        "G42": np.array([0.0, -22.5]),
    },
    "unit": "rad/s (numerator roots)",
    "where": (
        "G11 eq 4.66 line 1858; G12 eq 4.67 line 1860; G21 eq 4.68 line 1862; G22 eq 4.69 line 1864; "
        "G31 eq 4.70 line 1866; G32 eq 4.71 line 1868; G41 eq 4.72 line 1870; G42 eq 4.73 line 1872"
    ),
    "note": (
        "G_ij: row i = state of x = [v, omega, theta3_dot, theta3], column j = input Va_j. G31/G32 "
        "numerators printed s^2(s+...) (double zero at origin), G41/G42 s(s+...). ODD: G32/G42 "
        "zero printed 22,5 while every other input-2 zero is ~23.5 (G12: 23,53); the printed A,B "
        "give ~-23.5 for that zero - possible misprint of 23,5, transcribed as printed."
    ),
}

# ---------------------------------------------------------------------------
# Chapter 5 - PI (pole placement)
# ---------------------------------------------------------------------------

C_FREERUN_EQ_5_1 = {
    "value": np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]),
    "unit": "-",
    "where": "eq 5.1, line 1915 (3 columns explained on line 1921)",
    "note": "2x3; multiplies the reduced state [omega, theta3_dot, theta3] (first row/column of A removed, v dropped). Outputs omega, theta3.",
}

C_INDOOR_EQ_5_2 = {
    "value": np.array([[0.0, 1.0, 0.0, 0.0]]),
    "unit": "-",
    "where": "eq 5.2, line 1917",
    "note": "1x4; multiplies x = [v, omega, theta3_dot, theta3]. Output omega.",
}

C_JOYSTICK_EQ_5_3 = {
    "value": np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0]]),
    "unit": "-",
    "where": "eq 5.3, line 1919",
    "note": "2x4; multiplies x = [v, omega, theta3_dot, theta3]. Outputs v, omega.",
}

INTEGRATOR_STATES_EQ_5_6 = {
    "value": {"Freerun": ["omega", "theta3"], "Indoor": ["omega"], "Joystick": ["v", "omega"]},
    "unit": "-",
    "where": "eq 5.6, line 1941; augmented system eq 5.4 line 1933, control law u = -[K : -kI][x; xi] eq 5.5 line 1937",
    "note": "xi integrates the output error; augmented state = [x; xi] with the mode's x (3 states for Freerun, 4 otherwise).",
}

PI_DESIGN_SPECS = {
    "value": {"settling_time_5pct_max": 1.0, "zeta": 1.0, "dominant_pole": -3.0, "integrator_poles": -50.0},
    "unit": {"settling_time_5pct_max": "s", "zeta": "-", "dominant_pole": "1/s", "integrator_poles": "1/s"},
    "where": "sec 5.2, lines 1963 (t_s(5%) <= 1 s), 1973 (zeta = 1), 1979 (poles at -3), 1981 (integrator poles -50); eq 5.12 line 1977 t_s = 3/(zeta*omega_n)",
}

PI_DESIRED_POLES = {
    "value": {
        "Freerun": np.array([-50.0, -50.0, -5.0, -3.0, -3.0]),
        "Indoor": np.array([-50.0, -7.0, -5.0, -3.0, -3.0]),
        "Joystick": np.array([-50.0, -50.0, -7.0, -5.0, -3.0, -3.0]),
    },
    "unit": "1/s",
    "where": "eq 5.13 line 1985 (Freerun), eq 5.14 line 1987 (Indoor), eq 5.15 line 1989 (Joystick)",
    "note": "Counts fit the augmented orders: Freerun 3+2, Indoor 4+1, Joystick 4+2.",
}

PI_K_FREERUN = {
    "value": np.array([[6.0, -44.5, -410.5], [-6.3, -45.5, -417.4]]),
    "unit": "V per state unit",
    "where": "eq 5.16, line 1993",
    "note": "2x3; multiplies [omega, theta3_dot, theta3]; rows = [Va1, Va2].",
}
PI_KI_FREERUN = {
    "value": np.array([[-30.5, 575.9], [31.3, 587.8]]),
    "unit": "V per integrated-state unit",
    "where": "eq 5.17, line 1995",
    "note": "2x2; multiplies xi = [int omega-error, int theta3-error].",
}
PI_K_INDOOR = {
    "value": np.array([[-123.1, -1.6, -93.9, -416.9], [-120.6, 3.8, -92.1, -410.3]]),
    "unit": "V per state unit",
    "where": "eq 5.18, line 1997",
    "note": "2x4; multiplies [v, omega, theta3_dot, theta3]. Unlike the other modes the omega column (-1.6, 3.8) is not of opposite-sign/similar magnitude; printed as is.",
}
PI_KI_INDOOR = {
    "value": np.array([[-7.7], [1.0]]),
    "unit": "V per integrated-state unit",
    "where": "eq 5.19, line 1999",
    "note": "2x1; multiplies xi = int omega-error. Asymmetric between motors (-7.7 vs 1), unlike Freerun/Joystick omega integrator gains; printed as is.",
}
PI_K_JOYSTICK = {
    "value": np.array([[-527.1, 6.2, -282.2, -1056.1], [-537.2, -6.1, -287.8, -1075.6]]),
    "unit": "V per state unit",
    "where": "eq 5.20, line 2001",
    "note": "2x4; multiplies [v, omega, theta3_dot, theta3].",
}
PI_KI_JOYSTICK = {
    "value": np.array([[734.4, -30.7], [748.7, 31.1]]),
    "unit": "V per integrated-state unit",
    "where": "eq 5.21, line 2003",
    "note": "2x2; multiplies xi = [int v-error, int omega-error].",
}

TS_DISCRETE = {"value": 0.02, "unit": "s", "where": "sec 5.2.1, line 2011 (zero-order hold); also line 2799 (prototype)"}

A_D_EQ_5_22 = {
    "value": np.array([
        [0.8288, -0.0006, -0.0091, -0.8897],
        [-0.0114, 0.6290, -0.0003, -0.0553],
        [0.3771, 0.0011, 1.0225, 2.2015],
        [0.0039, 0.0, 0.0202, 1.0225],
    ]),
    "unit": "-",
    "where": "eq 5.22, line 2015 (Ts = 0.02 s, line 2011)",
    "note": "4x4; multiplies x[k] = [v, omega, theta3_dot, theta3].",
}

B_D_EQ_5_22 = {
    "value": np.array([
        [0.0055, 0.0053],
        [0.0392, -0.0385],
        [-0.0120, -0.0117],
        [-0.0001, -0.0001],
    ]),
    "unit": "per V",
    "where": "eq 5.22, line 2017",
    "note": "4x2; multiplies u[k] = [Va1, Va2].",
}

PI_D_K_FREERUN = {
    "value": np.array([[4.0, -28.9, -284.5], [-4.2, -29.5, -288.7]]),
    "unit": "V per state unit",
    "where": "eq 5.23, line 2021",
    "note": "2x3; multiplies [omega, theta3_dot, theta3].",
}
PI_D_KI_FREERUN = {
    "value": np.array([[-23.4, 334.9], [23.9, 341.8]]),
    "unit": "V per integrated-state unit",
    "where": "eq 5.24, line 2023",
    "note": "2x2; multiplies xi = [omega, theta3] integrators.",
}
PI_D_K_INDOOR = {
    "value": np.array([[-77.9, -4.3, -57.6, -284.5], [-89.6, -0.02, -66.9, -318.2]]),
    "unit": "V per state unit",
    "where": "eq 5.25, line 2025",
    "note": "2x4; multiplies [v, omega, theta3_dot, theta3]. Omega column (-4.3, -0.02) same sign, asymmetric; printed as is.",
}
PI_D_KI_INDOOR = {
    "value": np.array([[0.9], [11.8]]),
    "unit": "V per integrated-state unit",
    "where": "eq 5.26, line 2027",
    "note": "2x1; multiplies omega integrator. Both entries positive and very unequal (0.9 vs 11.8); printed as is.",
}
PI_D_K_JOYSTICK = {
    "value": np.array([[-329.9, 4.1, -175.7, -687.4], [-335.5, -4.1, -178.8, -698.2]]),
    "unit": "V per state unit",
    "where": "eq 5.27, line 2029",
    "note": "2x4; multiplies [v, omega, theta3_dot, theta3].",
}
PI_D_KI_JOYSTICK = {
    "value": np.array([[437.3, -23.5], [444.8, 23.8]]),
    "unit": "V per integrated-state unit",
    "where": "eq 5.28, line 2031",
    "note": "2x2; multiplies xi = [v, omega] integrators.",
}

# ---------------------------------------------------------------------------
# Chapter 5 - LQR
# ---------------------------------------------------------------------------

TABLE_5_1_MAX_ACCEPTABLE = {
    "value": {"v": 1.0, "omega": 0.3, "theta3_dot": 0.1, "theta3": 0.1, "Va1": 24.0, "Va2": 24.0},
    "unit": {"v": "m/s", "omega": "rad/s", "theta3_dot": "rad/s", "theta3": "rad", "Va1": "V", "Va2": "V"},
    "where": "Table 5.1, lines 2049-2058",
    "note": "Bryson's rule (eqs 5.29-5.30): Q_ii = 1/x_i,max^2, R_jj = 1/u_j,max^2. Va1 = right motor, Va2 = left motor.",
}

LQR_Q_BRYSON_EQ_5_31 = {
    "value": np.diag([1.0, 11.1, 100.0, 100.0, 100.0, 100.0]),
    "unit": "-",
    "where": "eq 5.31, line 2063",
    "note": "6x6 Joystick augmented state [v, omega, theta3_dot, theta3, xi_v, xi_omega]; printed with decimal point (11.1).",
}
LQR_R_BRYSON_EQ_5_32 = {
    "value": np.diag([0.00174, 0.00174]),
    "unit": "1/V^2",
    "where": "eq 5.32, line 2065",
    "note": "2x2 on [Va1, Va2]; printed with decimal point.",
}

LQR_Q_FREERUN = {
    "value": np.diag([11.1, 1.0, 100.0, 100.0, 100.0]),
    "unit": "-",
    "where": "eq 5.34, line 2086",
    "note": "5x5 on [omega, theta3_dot, theta3, xi_omega, xi_theta3].",
}
LQR_R_FREERUN = {"value": np.diag([0.001, 0.001]), "unit": "1/V^2", "where": "eq 5.34, line 2086", "note": "2x2 on [Va1, Va2]."}
LQR_Q_INDOOR = {
    "value": np.diag([1.0, 11.1, 1.0, 100.0, 100.0]),
    "unit": "-",
    "where": "eq 5.35, line 2088",
    "note": "5x5 on [v, omega, theta3_dot, theta3, xi_omega].",
}
LQR_R_INDOOR = {"value": np.diag([0.001, 0.001]), "unit": "1/V^2", "where": "eq 5.35, line 2088", "note": "2x2 on [Va1, Va2]."}
LQR_Q_JOYSTICK = {
    "value": np.diag([1.0, 11.1, 1.0, 100.0, 100.0, 100.0]),
    "unit": "-",
    "where": "eq 5.36, line 2090",
    "note": "6x6 on [v, omega, theta3_dot, theta3, xi_v, xi_omega].",
}
LQR_R_JOYSTICK = {"value": np.diag([0.001, 0.001]), "unit": "1/V^2", "where": "eq 5.36, line 2090", "note": "2x2 on [Va1, Va2]."}

LQR_K_FREERUN = {
    "value": np.array([[71.0, -32.3, -360.1], [-69.9, -32.8, -364.3]]),
    "unit": "V per state unit",
    "where": "eq 5.38, line 2104",
    "note": "2x3; multiplies [omega, theta3_dot, theta3].",
}
LQR_KI_FREERUN = {
    "value": np.array([[-225.2, 221.9], [221.9, 225.2]]),
    "unit": "V per integrated-state unit",
    "where": "eq 5.39, line 2106",
    "note": "2x2; multiplies [xi_omega, xi_theta3].",
}
LQR_K_INDOOR = {
    "value": np.array([[-43.1, 71.0, -46.9, -359.5], [-43.5, -69.9, -47.7, -363.8]]),
    "unit": "V per state unit",
    "where": "eq 5.40, line 2108",
    "note": "2x4; multiplies [v, omega, theta3_dot, theta3].",
}
LQR_KI_INDOOR = {
    "value": np.array([[-225.2], [221.9]]),
    "unit": "V per integrated-state unit",
    "where": "eq 5.41, line 2110",
    "note": "2x1; multiplies xi_omega.",
}
LQR_K_JOYSTICK = {
    "value": np.array([[-216.8, 71.1, -128.5, -582.2], [-219.8, -70.0, -130.5, -589.9]]),
    "unit": "V per state unit",
    "where": "eq 5.42, line 2112",
    "note": "2x4; multiplies [v, omega, theta3_dot, theta3].",
}
LQR_KI_JOYSTICK = {
    "value": np.array([[221.9, -225.3], [225.3, 221.9]]),
    "unit": "V per integrated-state unit",
    "where": "eq 5.43, line 2114",
    "note": "2x2; multiplies [xi_v, xi_omega].",
}

LQR_CLOSED_LOOP_POLES = {
    "value": {
        "Freerun": np.array([-362.7, -31.1, -9.9, -3.0, -0.9]),
        "Indoor": np.array([-362.7, -35.2, -9.1, -3.0, -0.6]),
        "Joystick": np.array([-362.7, -35.0, -9.7, -3.0, -1.8 + 1.2j, -1.8 - 1.2j]),
    },
    "unit": "1/s",
    "where": "eq 5.44 line 2118 (Freerun), eq 5.45 line 2120 (Indoor), eq 5.46 line 2122 (Joystick)",
}

LQR_D_K_FREERUN = {
    "value": np.array([[11.1, -24.5, -273.6], [-11.1, -25.0, -277.4]]),
    "unit": "V per state unit",
    "where": "eq 5.51, line 2144",
    "note": "2x3; multiplies [omega, theta3_dot, theta3].",
}
LQR_D_KI_FREERUN = {
    "value": np.array([[-45.4, 149.0], [45.5, 151.9]]),
    "unit": "V per integrated-state unit",
    "where": "eq 5.52, line 2146",
    "note": "2x2; multiplies [xi_omega, xi_theta3].",
}
LQR_D_K_INDOOR = {
    "value": np.array([[-35.5, 11.1, -36.7, -286.3], [-35.8, -11.1, -37.4, -290.1]]),
    "unit": "V per state unit",
    "where": "eq 5.53, line 2148",
    "note": "2x4; multiplies [v, omega, theta3_dot, theta3].",
}
LQR_D_KI_INDOOR = {
    "value": np.array([[-45.5], [45.4]]),
    "unit": "V per integrated-state unit",
    "where": "eq 5.54, line 2150",
    "note": "2x1; multiplies xi_omega.",
}
LQR_D_K_JOYSTICK = {
    "value": np.array([[-157.3, 11.2, -93.9, -442.0], [-159.8, -11.1, -95.6, -448.6]]),
    "unit": "V per state unit",
    "where": "eq 5.55, line 2152",
    "note": "2x4; multiplies [v, omega, theta3_dot, theta3].",
}
LQR_D_KI_JOYSTICK = {
    "value": np.array([[154.3, -45.5], [157.1, 45.4]]),
    "unit": "V per integrated-state unit",
    "where": "eq 5.56, line 2154",
    "note": "2x2; multiplies [xi_v, xi_omega].",
}

# ---------------------------------------------------------------------------
# Section 5.4 - sliding mode (MD), continuous time only (line 2166)
# ---------------------------------------------------------------------------

SMC_REDUCED_A_EQ_5_57 = {
    "value": np.array([
        [-9.32, 0.0, -48.38],
        [20.5, -0.0001, 118.54],
        [0.0, 1.0, 0.0],
    ]),
    "unit": "SI",
    "where": "eq 5.57, line 2183",
    "note": (
        "3x3; multiplies [v, theta3_dot, theta3]; left side [v_dot, theta3_ddot, theta3_dot]. "
        "omega dynamics removed, Va1 = Va2 = Va (line 2175). ODD: entry (2,2) printed -0,0001 "
        "whereas the corresponding A[2,2] of eq 4.63 is printed 0."
    ),
}
SMC_REDUCED_B_EQ_5_57 = {
    "value": np.array([0.59, -1.29, 0.0]),
    "unit": "per V",
    "where": "eq 5.57, line 2183",
    "note": "3x1; multiplies the common input Va (scalar).",
}

SMC_RHO = {"value": 24.0, "unit": "V", "where": "sec 5.4.1, line 2305 (rho = max control action 24 V); eq 5.83 line 2303"}
SMC_EPSILON = {"value": 0.01, "unit": "- (same unit as sigma)", "where": "sec 5.4.1, line 2307; u_un = -rho*sigma/(|sigma|+eps), eq 5.83 line 2303"}
SMC_S2_CHOICE = {"value": 1.0, "unit": "-", "where": "sec 5.4.1, line 2247 (S2 = 1, so S = [M 1] Tr, eq 5.70 line 2249)"}

SMC_INDOOR_TR_EQ_5_63 = {
    "value": np.array([
        [0.9104, 0.4137, 0.0],
        [0.0, 0.0, 1.0],
        [-0.4137, 0.9104, 0.0],
    ]),
    "unit": "-",
    "where": "eq 5.63, line 2217 (QR factorisation, line 2215)",
    "note": "3x3; z = Tr x with x = [v, theta3_dot, theta3] (line 2203); z1 = z[0:2], z2 = z[2] (eq 5.60, n=3, m=1).",
}
SMC_INDOOR_REGULAR_FORM_EQ_5_64 = {
    "value": {
        "A11": np.array([[0.0, 5.0009], [0.4137, 0.0]]),
        "A12": np.array([[0.0], [0.9104]]),
        "A21": np.array([[20.5018, 127.9349]]),
        "A22": -9.3166,
        "B2": -1.4160,
    },
    "unit": "SI",
    "where": "eq 5.64, line 2221",
    "note": "z1_dot = A11 z1 + A12 z2; z2_dot = A21 z1 + A22 z2 + B2 u (printed '- 9,3166 z2 - 1,4160 u'; signs stored in A22, B2). A11 2x2 and A21 1x2 multiply z1 (2x1); A12 2x1 and A22 scalar multiply z2.",
}
SMC_INDOOR_Q_EQ_5_77 = {
    "value": np.diag([1.0, 1.0, 100.0]),
    "unit": "-",
    "where": "eq 5.77, line 2277",
    "note": "3x3 on [v, theta3_dot, theta3] (Q_Indoor of eq 5.35 with omega terms removed).",
}
SMC_INDOOR_QHAT_EQ_5_78 = {
    "value": {"Q_hat": np.diag([1.0, 100.0]), "Q22": 1.0},
    "unit": "-",
    "where": "eq 5.78, line 2281",
    "note": "Q_hat 2x2 weights z1; Q22 scalar weights the virtual control. ODD (formula): eq 5.76 line 2273 prints Q_hat = Q11 - Q12 Q22' Q12' (transpose where Q22^-1 is expected).",
}
SMC_INDOOR_M_EQ_5_79 = {
    "value": np.array([1.5528, 10.8194]),
    "unit": "-",
    "where": "eq 5.79, line 2285",
    "note": "1x2; z2 = -M z1 on the surface (eq 5.67); multiplies z1.",
}
SMC_INDOOR_S_EQ_5_80 = {
    "value": np.array([1.0, 1.5528, 10.8194]),
    "unit": "V-free surface coefficients",
    "where": "eq 5.80, line 2289",
    "note": "sigma = S x; 1x3 multiplies [v, theta3_dot, theta3]. No integral action in Indoor (line 2191).",
}
SMC_INDOOR_UEQ_EQ_5_82 = {
    "value": np.array([15.9038, 7.6409, 95.8353]),
    "unit": "V per state unit",
    "where": "eq 5.82, line 2299 (u_eq = -[SB]^-1 S A x, eq 5.81 line 2295)",
    "note": "1x3; u_eq = row * [v, theta3_dot, theta3] (positive sign as printed, applied to both motors).",
}
SMC_INDOOR_LAW_EQ_5_84 = {
    "value": {
        "u_omega": np.array([[71.0, -225.2], [-69.9, 221.9]]),
        "u_eq": np.array([[15.9, 7.64, 95.83], [15.9, 7.64, 95.83]]),
        "rho": 24.0,
        "epsilon": 0.01,
    },
    "unit": {"u_omega": "V per state unit", "u_eq": "V per state unit", "rho": "V", "epsilon": "-"},
    "where": "eq 5.84, lines 2311-2315",
    "note": (
        "u = u_omega + u_eq + u_un. u_omega (2x2) multiplies [omega, omega_e]; its entries are the LQR "
        "Indoor omega gains (eq 5.40 column 2 and eq 5.41); sign convention relative to eq 5.5 and "
        "the meaning of omega_e (integrated omega error?) are not spelled out. u_eq (2x3, rounded "
        "copy of eq 5.82) multiplies [v, theta3_dot, theta3]. u_un = [-24 sigma/(|sigma|+0.01)] on both rows."
    ),
}

SMC_FREERUN_A_EQ_5_85 = {
    "value": np.array([[-0.0001, 118.54], [1.0, 0.0]]),
    "unit": "SI",
    "where": "eq 5.85, line 2321",
    "note": "2x2; multiplies [theta3_dot, theta3]; left side [theta3_ddot, theta3_dot]. v dynamics dropped.",
}
SMC_FREERUN_B_EQ_5_85 = {
    "value": np.array([-1.29, 0.0]),
    "unit": "per V",
    "where": "eq 5.85, line 2321",
    "note": "2x1; multiplies the common input Va.",
}
SMC_FREERUN_C_AUG = {
    "value": np.array([[0.0, 1.0]]),
    "unit": "-",
    "where": "sec 5.4.2, line 2329 (augmented as eq 5.4); xi_e = theta3_ref - theta3 (line 2327)",
    "note": "1x2 on [theta3_dot, theta3]; differs from C_Freerun of eq 5.1 (2x3) because omega is removed here.",
}
SMC_FREERUN_TR_EQ_5_87 = {
    "value": np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]]),
    "unit": "-",
    "where": "eq 5.87, line 2333",
    "note": "3x3 permutation; z = Tr [theta3_dot, theta3, xi_e] = [theta3, xi_e, theta3_dot]; z1 = z[0:2], z2 = z[2].",
}
SMC_FREERUN_REGULAR_FORM_EQ_5_88 = {
    "value": {
        "A11": np.array([[0.0, 0.0], [-1.0, 0.0]]),
        "A12": np.array([[1.0], [0.0]]),
        "A21": np.array([[118.5418, 0.0]]),
        "A22": -0.0001,
        "B2": -1.2891,
    },
    "unit": "SI",
    "where": "eq 5.88, line 2337",
    "note": (
        "z1_dot = A11 z1 + A12 z2; z2_dot = A21 z1 + A22 z2 + B2 u. z1 = [theta3, xi_e], z2 = theta3_dot. "
        "Line 2339 gives S1 in R^{m x (n+l)-m} and S2 in R^l (S2 should be m x m; printed so)."
    ),
}
SMC_FREERUN_Q_EQ_5_89 = {
    "value": np.diag([1.0, 100.0, 100.0]),
    "unit": "-",
    "where": "eq 5.89, line 2345",
    "note": "3x3 on [theta3_dot, theta3, xi_e] (Q_Freerun of eq 5.34 without omega terms). No M or Q_hat printed for Freerun.",
}
SMC_FREERUN_S_EQ_5_90 = {
    "value": np.array([1.0, 10.9545, -10.0]),
    "unit": "-",
    "where": "eq 5.90, line 2349",
    "note": "sigma = S_hat [x; xi_e]; 1x3 multiplies [theta3_dot, theta3, xi_e].",
}
SMC_FREERUN_UEQ_EQ_5_91 = {
    "value": np.array([8.4976, 99.7132, 0.0]),
    "unit": "V per state unit",
    "where": "eq 5.91, line 2353",
    "note": "1x3 multiplies [theta3_dot, theta3, xi_e].",
}
SMC_FREERUN_LAW_EQ_5_92 = {
    "value": {
        "u_omega": np.array([[71.0, -225.2], [-69.9, 221.9]]),
        "u_eq": np.array([[8.49, 99.71, 0.0], [8.49, 99.71, 0.0]]),
        "rho": 24.0,
        "epsilon": 0.01,
    },
    "unit": {"u_omega": "V per state unit", "u_eq": "V per state unit", "rho": "V", "epsilon": "-"},
    "where": "eq 5.92, lines 2357-2361",
    "note": (
        "u_omega (2x2) multiplies [omega, omega_e] (same numbers as Indoor, eq 5.84; LQR Indoor omega gains). "
        "u_eq (2x3) multiplies [theta3_dot, theta3, xi_e]; printed 8,49 (not 8,50) from 8,4976. "
        "u_un = -24 sigma/(|sigma|+0,01) on both rows."
    ),
}

SMC_JOYSTICK_C_AUG = {
    "value": np.array([[1.0, 0.0, 0.0]]),
    "unit": "-",
    "where": "sec 5.4.3, line 2367; xi_e = v_ref - v",
    "note": "1x3 on [v, theta3_dot, theta3] (system of eq 5.57).",
}
SMC_JOYSTICK_TR_EQ_5_93 = {
    "value": np.array([
        [0.9104, 0.4137, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
        [0.0, 0.0, 0.0, 1.0],
        [-0.4137, 0.9104, 0.0, 0.0],
    ]),
    "unit": "-",
    "where": "eq 5.93, line 2369",
    "note": "4x4; z = Tr [v, theta3_dot, theta3, xi_e]; z1 = z[0:3], z2 = z[3].",
}
SMC_JOYSTICK_REGULAR_FORM_EQ_5_94 = {
    "value": {
        "A11": np.array([[0.0, 5.0009, 0.0], [0.4137, 0.0, 0.0], [-0.9104, 0.0, 0.0]]),
        "A12": np.array([[0.0], [0.9104], [0.4137]]),
        "A21": np.array([[20.5018, 127.9349, 0.0]]),
        "A22": -9.3166,
        "B2": -1.4160,
    },
    "unit": "SI",
    "where": "eq 5.94, lines 2373-2375 (the z2 line 2375 carries no equation number)",
    "note": "z1_dot = A11 z1 + A12 z2 (3x3, 3x1); z2_dot = A21 z1 + A22 z2 + B2 u. No M or Q_hat printed for Joystick.",
}
SMC_JOYSTICK_Q_EQ_5_95 = {
    "value": np.diag([1.0, 1.0, 100.0, 100.0]),
    "unit": "-",
    "where": "eq 5.95, line 2379",
    "note": "4x4 on [v, theta3_dot, theta3, xi_e] (Q_Joystick of eq 5.36 without omega terms).",
}
SMC_JOYSTICK_LAW_EQ_5_96 = {
    "value": {
        "u_omega": np.array([[71.1, -225.3], [-70.0, 221.9]]),
        "u_eq": np.array([[22.97, 13.88, 125.0, 0.0], [22.97, 13.88, 125.0, 0.0]]),
        "rho": 24.0,
        "epsilon": 0.01,
    },
    "unit": {"u_omega": "V per state unit", "u_eq": "V per state unit", "rho": "V", "epsilon": "-"},
    "where": "eq 5.96, lines 2383-2389",
    "note": (
        "ODD: u_omega is printed as a 2x2 matrix times the 1-element vector [omega_e] (line 2385) - "
        "size mismatch; Indoor/Freerun multiply [omega, omega_e]. The numbers equal LQR Joystick omega "
        "gains (eq 5.42 column 2 = [71.1, -70], eq 5.43 column 2 = [-225.3, 221.9]), suggesting "
        "[omega, omega_e]. u_eq (2x4) multiplies [v, theta3_dot, theta3, xi_e]; only this 2-decimal "
        "version is printed (no full-precision u_eq for Joystick). u_un = -24 sigma/(|sigma|+0,01)."
    ),
}
SMC_JOYSTICK_S_EQ_5_97 = {
    "value": np.array([8.52, 4.97, 19.66, -10.0]),
    "unit": "-",
    "where": "eq 5.97, line 2393",
    "note": "sigma = S_hat [x; xi_e]; 1x4 multiplies [v, theta3_dot, theta3, xi_e]. Coefficient of v is not 1 (cf. Indoor eq 5.80).",
}

# ---------------------------------------------------------------------------
# Chapter 6 - simulation results and scenarios
# ---------------------------------------------------------------------------

SIM_LIMITS_SEC_6_1 = {
    "value": {
        "v_max": 0.5,
        "omega_max": 0.3,
        "control_fraction_max": 0.8,
        "control_voltage_at_80pct": 19.2,
        "max_motor_voltage_fig_6_1": 18.8,
    },
    "unit": {"v_max": "m/s", "omega_max": "rad/s", "control_fraction_max": "- (80 % of 24 V)",
             "control_voltage_at_80pct": "V", "max_motor_voltage_fig_6_1": "V"},
    "where": "sec 6.1, lines 2408-2409 (v_max, omega_max), 2411 (80 %, 19,2 V), 2413 (18,8 V, Joystick LQR step test, Fig 6.1)",
}

OPERATING_LIMIT_CONDITIONS_SEC_6_1 = {
    "value": {
        "1": {"v": 0.0, "omega": 0.0},
        "2": {"v": 0.5, "omega": 0.0},
        "3": {"v": 0.0, "omega": 0.3},
        "4": {"v": 0.5, "omega": 0.3},
    },
    "unit": {"v": "m/s", "omega": "rad/s"},
    "where": "sec 6.1, lines 2427-2435 (evaluated parameters listed lines 2421-2423)",
    "note": "Evaluated by varying initial conditions until the stability limit; other parameters nominal (Table 4.1). User longitudinal lean not evaluated in Freerun (line 2425).",
}

TABLE_6_1_FREERUN_LIMITS = {
    "value": {
        "PI": {"user_lateral_lean": {"1": None, "2": None, "3": None, "4": None},
               "chassis_longitudinal_lean": {"1": 0.229, "2": 0.154, "3": 0.228, "4": 0.155}},
        "LQR": {"user_lateral_lean": {"1": None, "2": None, "3": None, "4": None},
                "chassis_longitudinal_lean": {"1": 0.229, "2": 0.154, "3": 0.217, "4": 0.105}},
        "MD": {"user_lateral_lean": {"1": None, "2": None, "3": None, "4": None},
               "chassis_longitudinal_lean": {"1": 0.229, "2": 0.154, "3": 0.22, "4": 0.127}},
    },
    "unit": "rad (no unit printed in the table; presumably rad initial angle at the stability limit)",
    "where": "Table 6.1, lines 2439-2449",
    "note": "Keys '1'..'4' = conditions of sec 6.1. Printed '-' -> None (lateral lean had no influence, line 2483).",
}

TABLE_6_2_INDOOR_LIMITS = {
    "value": {
        "PI": {"user_longitudinal_lean": {"1": 0.362, "2": 0.293, "3": 0.361, "4": 0.292},
               "user_lateral_lean": {"1": None, "2": None, "3": None, "4": None},
               "chassis_longitudinal_lean": {"1": 0.229, "2": 0.154, "3": 0.229, "4": 0.154}},
        "LQR": {"user_longitudinal_lean": {"1": 0.22, "2": 0.217, "3": 0.205, "4": 0.203},
                "user_lateral_lean": {"1": None, "2": None, "3": None, "4": None},
                "chassis_longitudinal_lean": {"1": 0.229, "2": 0.154, "3": 0.228, "4": 0.153}},
        "MD": {"user_longitudinal_lean": {"1": 0.262, "2": 0.262, "3": 0.247, "4": 0.247},
               "user_lateral_lean": {"1": None, "2": None, "3": None, "4": None},
               "chassis_longitudinal_lean": {"1": 0.229, "2": 0.154, "3": 0.226, "4": 0.151}},
    },
    "unit": "rad (no unit printed in the table; presumably rad)",
    "where": "Table 6.2, lines 2451-2464",
    "note": "Keys '1'..'4' = conditions of sec 6.1. '-' -> None.",
}

TABLE_6_3_JOYSTICK_LIMITS = {
    "value": {
        "PI": {"user_longitudinal_lean": {"1": 0.396, "2": 0.271, "3": 0.396, "4": 0.27},
               "user_lateral_lean": {"1": None, "2": None, "3": None, "4": None},
               "chassis_longitudinal_lean": {"1": 0.178, "2": 0.146, "3": 0.178, "4": 0.146}},
        "LQR": {"user_longitudinal_lean": {"1": 0.364, "2": 0.245, "3": 0.361, "4": 0.238},
                "user_lateral_lean": {"1": None, "2": None, "3": None, "4": None},
                "chassis_longitudinal_lean": {"1": 0.218, "2": 0.153, "3": 0.217, "4": 0.153}},
        "MD": {"user_longitudinal_lean": {"1": 0.431, "2": 0.292, "3": 0.411, "4": 0.279},
               "user_lateral_lean": {"1": None, "2": None, "3": None, "4": None},
               "chassis_longitudinal_lean": {"1": 0.213, "2": 0.153, "3": 0.211, "4": 0.151}},
    },
    "unit": "rad (no unit printed in the table; presumably rad)",
    "where": "Table 6.3, lines 2466-2479",
    "note": "Keys '1'..'4' = conditions of sec 6.1. '-' -> None.",
}

ROBUSTNESS_CONDITIONS_SEC_6_1 = {
    "value": {
        "1": {"user_longitudinal_lean_deg": 15.0, "modes": ["Indoor", "Joystick"]},
        "2": {"chassis_initial_lean_deg": 10.0, "modes": ["Freerun", "Indoor", "Joystick"]},
        "3": {"v_ref": 0.5, "modes": ["Joystick"]},
    },
    "unit": {"user_longitudinal_lean_deg": "deg", "chassis_initial_lean_deg": "deg", "v_ref": "m/s"},
    "where": "sec 6.1, lines 2496-2502 (parameters varied listed lines 2489-2492)",
    "note": "Initial v and omega zero; non-evaluated parameters nominal.",
}

TABLE_6_4_ROBUSTNESS = {
    "value": {
        "PI": {
            "user_mass": {"Freerun-2": 121.0, "Indoor-1": 113.0, "Indoor-2": 121.0, "Joystick-1": 125.0, "Joystick-2": 82.0, "Joystick-3": 203.0},
            "chassis_mass": {"Freerun-2": 110.0, "Indoor-1": 269.0, "Indoor-2": 110.0, "Joystick-1": 945.0, "Joystick-2": 55.0, "Joystick-3": 152.0},
            "l3": {"Freerun-2": 0.65, "Indoor-1": 0.68, "Indoor-2": 0.58, "Joystick-1": 0.3, "Joystick-2": 0.2, "Joystick-3": 0.29},
            "l4": {"Freerun-2": 0.85, "Indoor-1": 0.5, "Indoor-2": 0.69, "Joystick-1": 0.44, "Joystick-2": 0.35, "Joystick-3": 0.45},
        },
        "LQR": {
            "user_mass": {"Freerun-2": 121.0, "Indoor-1": 100.0, "Indoor-2": 121.0, "Joystick-1": 117.0, "Joystick-2": 109.0, "Joystick-3": 252.0},
            "chassis_mass": {"Freerun-2": 110.0, "Indoor-1": 215.0, "Indoor-2": 110.0, "Joystick-1": 431.0, "Joystick-2": 97.0, "Joystick-3": 230.0},
            "l3": {"Freerun-2": 0.65, "Indoor-1": 1.43, "Indoor-2": 0.65, "Joystick-1": 0.39, "Joystick-2": 0.29, "Joystick-3": 0.38},
            "l4": {"Freerun-2": 0.85, "Indoor-1": 0.37, "Indoor-2": 0.85, "Joystick-1": 0.49, "Joystick-2": 0.43, "Joystick-3": 0.53},
        },
        "MD": {
            "user_mass": {"Freerun-2": 130.0, "Indoor-1": 109.0, "Indoor-2": 121.0, "Joystick-1": 145.0, "Joystick-2": 108.0, "Joystick-3": 325.0},
            "chassis_mass": {"Freerun-2": 122.0, "Indoor-1": 2000.0, "Indoor-2": 110.0, "Joystick-1": 2000.0, "Joystick-2": 97.0, "Joystick-3": 261.0},
            "l3": {"Freerun-2": 0.7, "Indoor-1": 2.21, "Indoor-2": 0.65, "Joystick-1": 0.38, "Joystick-2": 0.27, "Joystick-3": 0.37},
            "l4": {"Freerun-2": 1.03, "Indoor-1": 0.37, "Indoor-2": 0.85, "Joystick-1": 0.55, "Joystick-2": 0.42, "Joystick-3": 0.51},
        },
    },
    "unit": {"user_mass": "kg (row says 'Peso'; no unit printed)", "chassis_mass": "kg (row says 'Peso'; no unit printed)",
             "l3": "m (no unit printed)", "l4": "m (no unit printed)"},
    "where": "Table 6.4, lines 2506-2522",
    "note": (
        "Keys '<mode>-<condition>' with conditions of lines 2496-2500. The extracted header rows "
        "(2508-2510) are misaligned by one column (six data columns, condition labels 1a 2a 1a 2a 3a "
        "shifted right); mapping used: col1 Freerun-2, cols2-3 Indoor-1/2, cols4-6 Joystick-1/2/3, "
        "consistent with the text (lines 2524-2528). MD chassis_mass Indoor-1 and Joystick-1 are "
        "printed '+2000' (= more than 2000 kg, line 2526); stored 2000.0 as a lower bound."
    ),
}

SCENARIO_FREERUN_TRAJECTORY = {
    "value": {
        "user_lean_accel_profile": [0.0, 0.05, 0.0],
        "user_lean_accel_window": [1.0, 4.0],
        "user_lean_decel_profile": [0.0, -0.05, 0.0],
        "user_lean_decel_window": [15.0, 18.0],
        "omega_ref_ramp_accel": 0.15,
        "user_lateral_lean_range": [-0.3, 0.3],
    },
    "unit": {"user_lean_accel_profile": "rad", "user_lean_accel_window": "s", "user_lean_decel_profile": "rad",
             "user_lean_decel_window": "s", "omega_ref_ramp_accel": "rad/s^2", "user_lateral_lean_range": "rad"},
    "where": "sec 6.2, line 2543 (Figs 6.2-6.5)",
    "note": (
        "Printed '0 rad / 0,05 rad / 0 rad no intervalo 1s < t < 4s' - the shape/times inside the window "
        "are not given in text (only Fig 6.2). omega_ref ramp start/stop times are not printed. Lateral lean "
        "proportional to omega_ref. No disturbances."
    ),
}

SCENARIO_CHASSIS_FORCE_PULSES = {
    "value": {
        "force_height": 0.35,
        "initial_speed": 0.0,
        "pulse_width": 0.1,
        "pulse_period": 1.0,
        "window": [1.0, 9.0],
        "first_amplitude": 1.0,
        "growth_factor_per_second": 2.0,
        "last_amplitude": 256.0,
        "last_amplitude_time": 9.0,
    },
    "unit": {"force_height": "m", "initial_speed": "m/s", "pulse_width": "s", "pulse_period": "s", "window": "s",
             "first_amplitude": "N", "growth_factor_per_second": "-", "last_amplitude": "N", "last_amplitude_time": "s"},
    "where": "sec 6.2, line 2580 (Freerun, Figs 6.7-6.9 left); eq 4.45 force at 0,35 m (user CM height)",
    "note": "Chair initially stopped. 'dobram o seu valor a cada segundo' (doubling).",
}

SCENARIO_TERRAIN_PULSES = {
    "value": {
        "initial_speed": 0.5,
        "pulse_width": 0.1,
        "pulse_period": 1.0,
        "window": [1.0, 9.0],
        "first_amplitude": 0.25,
        "last_amplitude": 64.0,
        "last_amplitude_time": 9.0,
    },
    "unit": {"initial_speed": "m/s", "pulse_width": "s", "pulse_period": "s", "window": "s",
             "first_amplitude": "N", "last_amplitude": "N", "last_amplitude_time": "s"},
    "where": "sec 6.2, lines 2580-2582 (Freerun, Figs 6.7-6.9 right)",
    "note": "'Da mesma forma' - same pulse timing/doubling as the chassis pulses is implied; simulates steps in the terrain.",
}

SCENARIO_TERRAIN_NOISE = {
    "value": {"frequency": 10.0, "std_dev": 10.0},
    "unit": {"frequency": "Hz", "std_dev": "N"},
    "where": "Freerun sec 6.2 line 2604 (Fig 6.10); Indoor sec 6.3 line 2663 (Fig 6.16); Joystick sec 6.4 line 2760 (Fig 6.26)",
    "note": "Gaussian noise added to the terrain-irregularity forces. Indoor: starts when the chair starts moving, together with the user lean. Joystick: no parameters restated.",
}

SCENARIO_INDOOR_TRAJECTORY = {
    "value": {"user_lean": 0.1, "user_lean_window": [2.0, 18.0], "user_lateral_lean_range": [-0.3, 0.3]},
    "unit": {"user_lean": "rad", "user_lean_window": "s", "user_lateral_lean_range": "rad"},
    "where": "sec 6.3, line 2618 (Figs 6.11-6.13); line 2637 says this is twice the Freerun lean",
    "note": "Line 2618 says omega_ref 'proporcional à inclinação lateral ... variando de -0,3 rad a 0,3 rad' - ambiguous whether the range is the lean (rad) or omega_ref.",
}

SCENARIO_INDOOR_PUSH_FORCE = {
    "value": {"force": 50.0, "height": 0.35, "window": [1.0, 8.0]},
    "unit": {"force": "N", "height": "m", "window": "s"},
    "where": "sec 6.3, line 2652 (Fig 6.15)",
    "note": "Constant force on the chassis 0.35 m above the coordinate centre (person pushing).",
}

SCENARIO_INDOOR_SLOPE = {
    "value": {"user_lean_uphill": 0.1, "slope_up": 0.1, "slope_up_window": [1.0, 3.0],
              "slope_down": -0.1, "slope_down_window": [4.0, 8.0], "user_lean_downhill": 0.0},
    "unit": {"user_lean_uphill": "rad", "slope_up": "rad", "slope_up_window": "s",
             "slope_down": "rad", "slope_down_window": "s", "user_lean_downhill": "rad"},
    "where": "sec 6.3, line 2672 (Fig 6.17)",
    "note": "Slope between 3 and 4 s not stated.",
}

SCENARIO_SMC_SURFACE_IC = {
    "value": {"v0": 0.5, "theta3_0": -0.1, "indoor_reaching_time": 0.02},
    "unit": {"v0": "m/s", "theta3_0": "rad", "indoor_reaching_time": "s"},
    "where": "Indoor sec 6.3 lines 2682 (ICs, Figs 6.18-6.19) and 2694 (enters sliding in 0,02 s); Joystick sec 6.4 line 2777 (same ICs, Figs 6.28-6.29)",
}

SCENARIO_JOYSTICK_TRAJECTORY = {
    "value": {"v_ref_ramp_accel": 0.25, "v_ref_max": 0.5, "omega_ref_ramp_accel": 0.15, "user_lean": 0.0},
    "unit": {"v_ref_ramp_accel": "m/s^2", "v_ref_max": "m/s", "omega_ref_ramp_accel": "rad/s^2", "user_lean": "rad"},
    "where": "sec 6.4, lines 2704 (0,25 m/s^2, 0,5 m/s), 2706 (no user lean), 2736 (0,25 m/s^2 and 0,15 rad/s^2 limits)",
    "note": "Ramp start/stop times not printed (trajectory only in Fig 6.2).",
}

SCENARIO_JOYSTICK_USER_LEAN = {
    "value": {"v_ref": 0.0, "omega_ref": 0.0, "user_lean_range": [-0.1, 0.1], "user_lean_rate": 0.1},
    "unit": {"v_ref": "m/s", "omega_ref": "rad/s", "user_lean_range": "rad",
             "user_lean_rate": "printed 'aceleração 0,1 rad/s^2' (unit as printed)"},
    "where": "sec 6.4, line 2738 (Fig 6.24)",
    "note": "Lean 'varia entre 0,1 rad e -0,1 rad'; times not printed.",
}

SCENARIO_JOYSTICK_PUSH_FORCE = {
    "value": {"force": 50.0, "height": 0.35},
    "unit": {"force": "N", "height": "m"},
    "where": "sec 6.4, line 2747 (Fig 6.25)",
    "note": "Continuous force, 'da mesma forma' as Indoor (Fig 6.15, 1-8 s), but the window is not restated; v should stay 0.",
}

SCENARIO_JOYSTICK_SLOPE = {
    "value": {"user_lean": 0.0, "v_ref": 0.5, "slope_range": [0.1, -0.1], "max_control_uphill": 18.0, "control_downhill": 0.0},
    "unit": {"user_lean": "rad", "v_ref": "m/s", "slope_range": "rad", "max_control_uphill": "V", "control_downhill": "V (printed 'próxima de 0 V')"},
    "where": "sec 6.4, lines 2769 (scenario, Fig 6.27) and 2775 (18 V, ~0 V)",
    "note": "Slope 'varia de 0,1 rad a -0,1 rad'; times not printed.",
}

CH6_PRINTED_OUTCOMES = {
    "value": {
        "freerun_PI_max_chassis_lean": 6.5e-3,
        "freerun_MD_max_chassis_lean": 1.4e-4,
        "indoor_LQR_speed_about": 0.7,
        "indoor_LQR_control_about": 12.0,
        "joystick_PI_v_undershoot": 0.02,
    },
    "unit": {"freerun_PI_max_chassis_lean": "rad", "freerun_MD_max_chassis_lean": "rad",
             "indoor_LQR_speed_about": "m/s", "indoor_LQR_control_about": "V", "joystick_PI_v_undershoot": "m/s"},
    "where": "lines 2560 (6,5e-3 rad), 2566 (1,4e-4 rad), 2639 (~0,7 m/s, ~12 V), 2732 (0,02 m/s non-minimum-phase dip, printed 'sobressinal')",
}

# ---------------------------------------------------------------------------
# Chapter 7 - prototype
# ---------------------------------------------------------------------------

PROTOTYPE_PI_D_K_FREERUN_EQ_7_1 = {
    "value": np.array([[4.097, -1.9, -34.33], [-4.117, -1.961, -34.878]]),
    "unit": "V per state unit",
    "where": "eq 7.1, line 2801 (Ts = 0.02 s, user mass neglected, line 2799); code lines 3944-3947",
    "note": (
        "2x3; multiplies [omega, theta3_dot, theta3] (code: vel_Ang, velAngle_Y, Err_AngleY). "
        "Appendix C line 3944 prints '-1,9*velAngle_Y' with a comma (C comma operator), not -1.9."
    ),
}
PROTOTYPE_PI_D_KI_FREERUN_EQ_7_2 = {
    "value": np.array([[-23.638, 20.347], [23.704, 20.969]]),
    "unit": "V per integrated-state unit",
    "where": "eq 7.2, line 2803; code lines 3949-3952",
    "note": "2x2; multiplies [omega error, theta3 error] integrators. Appendix C line 3950 prints 'KI*20,347' with a comma.",
}

CH7_PRINTED_MISC = {
    "value": {
        "eq_7_3_time_factor": 1000.0,
        "eq_7_3_ratio": 2.182,
        "encoder_counts_per_rev": 400.0,
        "control_saturation": 24.0,
        "code_constrain": 25.0,
        "test_smooth_lean_ref": 0.04,
        "test_irregular_lean_ref": 0.06,
        "test_push_max_lean": 0.025,
        "test_push_max_speed": 0.83,
        "test_push_max_voltage": 8.0,
        "test_uphill_lean_ref": 0.1,
        "test_downhill_lean_ref": -0.16,
        "test_slope_max_voltage": 7.0,
    },
    "unit": {
        "eq_7_3_time_factor": "ms -> s", "eq_7_3_ratio": "-", "encoder_counts_per_rev": "counts",
        "control_saturation": "V", "code_constrain": "V (Appendix C constrain(..., -25, 25))",
        "test_smooth_lean_ref": "rad", "test_irregular_lean_ref": "rad", "test_push_max_lean": "rad",
        "test_push_max_speed": "m/s", "test_push_max_voltage": "V", "test_uphill_lean_ref": "rad",
        "test_downhill_lean_ref": "rad", "test_slope_max_voltage": "V",
    },
    "where": (
        "eq 7.3 lines 2833-2835; line 2813 (400); line 2845 (24 V anti wind-up); Appendix C lines 3954/3959 (+-25); "
        "line 2897 (0,04 rad), 2904 (0,06 rad), 2916 (0,025 rad, 0,83 m/s, 8 V), 2930 (0,1 / -0,16 rad), 2932 (7 V)"
    ),
    "note": "Text says saturation 24 V (line 2845) but the printed code clamps at +-25 V before mapping to PWM.",
}
