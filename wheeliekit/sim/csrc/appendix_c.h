/* appendix_c.h - seed 001's appendix C firmware (Freerun, PI), its control path in C99.
 *
 * Arduino's I/O is replaced by two structs: the simulator fills fw_io (the encoder counters the
 * interrupts maintain, the MPU-6050 registers, the joystick ADC, millis()/micros()) and reads
 * fw_out (what analogWrite/digitalWrite would set on the two BTS7960 bridges). fw_config holds
 * the reading of the print and the ablation switches; all switches 0 = the print.
 * Line numbers Lnnnn refer to the thesis text 001_60b5c7d12ce4240a.txt.
 */
#ifndef WHEELIEKIT_APPENDIX_C_H
#define WHEELIEKIT_APPENDIX_C_H

#include <stdint.h>

typedef struct {
    int comma_reading;    /* 1: L3944 and L3949-3950 as a C compiler reads them (comma operators) */
    int ideal_velocity;   /* 1: wheel speeds from fw_io.v_R, v_L [m/s] instead of the counts */
    int no_velocity_filter; /* 1: velocity_filt = velocity (L3636, L3644 bypassed) */
    int ideal_pitch;      /* 1: kalAngleY_rad = fw_io.theta [rad] (no Kalman filter) */
    int ideal_pitch_rate; /* 1: velAngle_Y = fw_io.theta_rate [rad/s] (no finite difference) */
    int no_ki_ramp;       /* 1: KI = 150 from the first block (L3664 bypassed) */
    int design_law;       /* 1: not the print: u = -(K.x + Ki.xi) of a design in place of L3944-3952 */
    double K[2][3];       /* design_law: V per (rad/s, rad/s, rad) of (vel_Ang, velAngle_Y, kalAngleY_rad) */
    double Ki[2][2];      /* design_law: V per unit of xi = sums of Ts*(Err_vel_Ang, Err_AngleY) */
    double Ts;            /* design_law: s, the design's period */
} fw_config;

typedef struct {
    int32_t pulses_R, pulses_L; /* quadrature counts of the right and left encoders (L3320-3321) */
    double acc[3];            /* accelerometer registers 0x3B-0x40 (int16 values, 16384 per g) */
    double gyro[3];           /* gyroscope registers 0x43-0x48 (int16 values, 131 per deg/s) */
    int joy_x, joy_y;         /* analogRead(joyPinX), analogRead(joyPinY): 0..1023 */
    unsigned long millis;     /* ms */
    uint32_t micros;          /* us */
    double v_R, v_L;          /* truth for the ablations: wheel speeds [m/s] */
    double theta, theta_rate; /* truth for the ablations: pitch [rad], pitch rate [rad/s] */
} fw_io;

typedef struct {
    int duty_R, duty_L;       /* analogWrite value, 0..255 (L3968-3981) */
    int dir_R, dir_L;         /* +1: ENR pin driven (Output >= 0), -1: ENL pin driven */
    double command_R, command_L; /* Output_R, Output_L in PWM units before truncation (L3961-3962) */
} fw_out;

typedef struct {
    float Q_angle, Q_bias, R_measure; /* the library's defaults: 0.001, 0.003, 0.03 */
    float angle, bias, rate;          /* deg, deg/s, deg/s */
    float P[2][2];
} fw_kalman;

typedef struct {
    fw_config cfg;
    int32_t KI;
    int32_t prevPulses_L, dpulse_L, prevPulses_R, dpulse_R;
    double velocity_R, velocity_R_filt, velocity_L, velocity_L_filt, vel_Long, vel_Ang;
    fw_kalman kalmanX, kalmanY;
    double kalAngleX, kalAngleY, kalAngleY_rad, velAngle_Y, last_Angle_Y;
    uint32_t timer;
    unsigned long lastTime, timeChange;
    double joy_velLong, joy_velAng;
    float Ref_velLong_joy, Ref_velAng_joy;
    double Err_vel_Long, Err_vel_Ang, Err_AngleY, Ref_Ang;
    double Output_P_R, Output_I_R, Output_P_L, Output_I_L, Output_R, Output_L;
    double xi[2]; /* design_law's integrators */
} fw_state;

void fw_setup(fw_state *s, const fw_config *cfg, const fw_io *io);
void fw_loop(fw_state *s, const fw_io *io, fw_out *out);
unsigned long fw_state_size(void);

#endif
