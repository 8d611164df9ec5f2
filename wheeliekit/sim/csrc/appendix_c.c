/* appendix_c.c - the control path of seed 001's appendix C (Freerun mode, PI controller), the code
 * that balanced the prototype (ch. 7), transcribed to C99 for the simulator to step.
 *
 * Each statement cites the line of the thesis text (001_60b5c7d12ce4240a.txt) it comes from.
 * Left out, as they do not reach the motors: Serial, the I2C transactions (their result is the
 * register values in fw_io), the gyro-only and complementary angles (L3874-3891), the LCD.
 * The Kalman filter is the two-state (angle, gyro bias) filter of the library the sketch includes
 * (Kalman.h, Lauszus 2012; thesis Fig. 7.3), written here from its published equations with its
 * default noise settings, in single precision as the library computes.
 *
 * Readings where the print is ambiguous (docs/how-to/firmware.md, "The firmware in the loop"):
 *  - L3944 "-1,9*velAngle_Y" and L3950 "KI*20,347*Err_AngleY": decimal commas as meant (-1.9,
 *    20.347; eq 7.1-7.2), or, with cfg.comma_reading, C's comma operators as printed.
 *  - L3899-3934 (Erro): the braces broken by the page are read as the Ref_velLong_joy block
 *    repeated for Ref_velAng_joy inside the dead band's else.
 */
#include "appendix_c.h"

#include <math.h>

#define RAD_TO_DEG 57.295779513082320876798154814105 /* Arduino.h */
#define cC 0.01745329252                            /* L3346 */
/* Arduino.h's macros, as the sketch uses them on doubles */
#define constrain(amt, low, high) ((amt) < (low) ? (low) : ((amt) > (high) ? (high) : (amt)))
#define ard_abs(x) ((x) > 0 ? (x) : -(x))

unsigned long fw_state_size(void)
{
    return (unsigned long)sizeof(fw_state);
}

/* L3351-3356: map_double returns a float */
static float map_double(double x, double in_min, double in_max, double out_min, double out_max)
{
    return (float)((x - in_min) * (out_max - out_min) / (in_max - in_min) + out_min);
}

/* Kalman.h: constructor defaults */
static void kalman_init(fw_kalman *k)
{
    k->Q_angle = 0.001f;
    k->Q_bias = 0.003f;
    k->R_measure = 0.03f;
    k->angle = 0.0f;
    k->bias = 0.0f;
    k->rate = 0.0f;
    k->P[0][0] = k->P[0][1] = k->P[1][0] = k->P[1][1] = 0.0f;
}

/* Kalman.h getAngle(newAngle [deg], newRate [deg/s], dt [s]): predict with the bias-corrected rate,
 * then correct with the accelerometer angle; state (angle, bias), measurement H = [1 0]. */
static float kalman_angle(fw_kalman *k, float measured, float gyro_rate, float dt)
{
    float p00, p01, innovation, s, k0, k1;
    k->rate = gyro_rate - k->bias;
    k->angle += dt * k->rate;
    k->P[0][0] += dt * (dt * k->P[1][1] - k->P[0][1] - k->P[1][0] + k->Q_angle);
    k->P[0][1] -= dt * k->P[1][1];
    k->P[1][0] -= dt * k->P[1][1];
    k->P[1][1] += k->Q_bias * dt;
    s = k->P[0][0] + k->R_measure;
    k0 = k->P[0][0] / s;
    k1 = k->P[1][0] / s;
    innovation = measured - k->angle;
    k->angle += k0 * innovation;
    k->bias += k1 * innovation;
    p00 = k->P[0][0];
    p01 = k->P[0][1];
    k->P[0][0] -= k0 * p00;
    k->P[0][1] -= k0 * p01;
    k->P[1][0] -= k1 * p00;
    k->P[1][1] -= k1 * p01;
    return k->angle;
}

void fw_setup(fw_state *s, const fw_config *cfg, const fw_io *io)
{
    double accX = io->acc[0], accY = io->acc[1], accZ = io->acc[2]; /* L3419-3421 */
    double roll = atan2(accY, accZ) * RAD_TO_DEG;                   /* L3438 (RESTRICT_PITCH, L3303) */
    double pitch = atan(-accX / sqrt(accY * accY + accZ * accZ)) * RAD_TO_DEG; /* L3439 */
    s->cfg = *cfg;
    s->KI = 0; /* L3313 */
    s->prevPulses_L = s->dpulse_L = s->prevPulses_R = s->dpulse_R = 0; /* L3320-3321 (globals: 0) */
    s->velocity_R = s->velocity_R_filt = s->velocity_L = s->velocity_L_filt = 0.0; /* L3322-3323 */
    s->vel_Long = s->vel_Ang = 0.0;                                     /* L3324-3325 */
    kalman_init(&s->kalmanX);
    kalman_init(&s->kalmanY);
    s->kalAngleX = s->kalAngleY = s->kalAngleY_rad = s->velAngle_Y = s->last_Angle_Y = 0.0;
    s->kalmanX.angle = (float)roll;  /* L3455 kalmanX.setAngle(roll) */
    s->kalmanY.angle = (float)pitch; /* L3461 kalmanY.setAngle(pitch) */
    s->timer = io->micros;           /* L3491 */
    s->lastTime = s->timeChange = 0; /* L3343-3344 (globals: 0) */
    s->joy_velLong = s->joy_velAng = 0.0;          /* L3287-3289 */
    s->Ref_velLong_joy = s->Ref_velAng_joy = 0.0f; /* L3291-3293 */
    s->Err_vel_Long = s->Err_vel_Ang = s->Err_AngleY = s->Ref_Ang = 0.0; /* L3295-3301 */
    s->Output_P_R = s->Output_I_R = s->Output_P_L = s->Output_I_L = 0.0; /* L3370-3371 */
    s->Output_R = s->Output_L = 0.0;                                     /* L3372-3373 */
    s->xi[0] = s->xi[1] = 0.0;
}

static void Angulo(fw_state *s, const fw_io *io) /* L3796 */
{
    double accX = io->acc[0], accY = io->acc[1], accZ = io->acc[2]; /* L3799-3801 */
    double gyroX = io->gyro[0], gyroY = io->gyro[1];                /* L3803-3804 */
    double dt = (double)(io->micros - s->timer) / 1000000;          /* L3807 */
    double roll, pitch, gyroXrate, gyroYrate;
    s->timer = io->micros;                                          /* L3809 */
    roll = atan2(accY, accZ) * RAD_TO_DEG;                          /* L3813 */
    pitch = atan(-accX / sqrt(accY * accY + accZ * accZ)) * RAD_TO_DEG; /* L3814 */
    gyroXrate = gyroX / 131.0;                                      /* L3822 */
    gyroYrate = gyroY / 131.0;                                      /* L3830 */
    if ((roll < -90 && s->kalAngleX > 90) || (roll > 90 && s->kalAngleX < -90)) { /* L3835 */
        s->kalmanX.angle = (float)roll;                             /* L3837 */
        s->kalAngleX = roll;                                        /* L3839 */
    } else {
        s->kalAngleX = kalman_angle(&s->kalmanX, (float)roll, (float)gyroXrate, (float)dt); /* L3842 */
    }
    if (ard_abs(s->kalAngleX) > 90) {                               /* L3845 */
        gyroYrate = -gyroYrate;                                     /* L3846 */
    }
    s->kalAngleY = kalman_angle(&s->kalmanY, (float)pitch, (float)gyroYrate, (float)dt); /* L3848 */
    s->kalAngleY_rad = s->kalAngleY * cC;                           /* L3895 */
    if (s->cfg.ideal_pitch) {
        s->kalAngleY_rad = io->theta; /* ablation: the true pitch instead of the filtered one */
    }
}

static void Erro(fw_state *s, const fw_io *io) /* L3899 */
{
    s->joy_velLong = io->joy_x;                                        /* L3900 */
    s->joy_velLong = map_double(s->joy_velLong, 0, 1023, -0.5, 0.5);   /* L3901 */
    s->joy_velAng = io->joy_y;                                         /* L3902 */
    s->joy_velAng = map_double(s->joy_velAng, 0, 1023, -0.3, 0.3);     /* L3903 */
    if (s->joy_velLong > s->Ref_velLong_joy) {                         /* L3905 */
        s->Ref_velLong_joy += 0.001;                                   /* L3906 */
    }
    if (s->joy_velLong < s->Ref_velLong_joy) {                         /* L3908 */
        s->Ref_velLong_joy += -0.001;                                  /* L3909 */
    }
    if (s->joy_velLong == s->Ref_velLong_joy) {                        /* L3911 */
        s->Ref_velLong_joy = (float)s->joy_velLong;                    /* L3912 */
    }
    if (s->joy_velAng < 0.04 && s->joy_velAng > -0.04) {               /* L3915 */
        s->Ref_velAng_joy = 0;                                         /* L3916 */
    } else {
        if (s->joy_velAng > s->Ref_velAng_joy) {                       /* L3919 */
            s->Ref_velAng_joy += 0.005;                                /* L3920 */
        }
        if (s->joy_velAng < s->Ref_velAng_joy) {                       /* L3929 */
            s->Ref_velAng_joy += -0.005;                               /* L3930 */
        }
        if (s->joy_velAng == s->Ref_velAng_joy) {                      /* L3932 */
            s->Ref_velAng_joy = (float)s->joy_velAng;                  /* L3933 */
        }
    }
    s->Ref_Ang = 0.1 * s->Ref_velLong_joy;                             /* L3936 */
    s->Err_vel_Long = s->Ref_velLong_joy - s->vel_Long;                /* L3938 */
    s->Err_vel_Ang = s->Ref_velAng_joy - s->vel_Ang;                   /* L3939 */
    s->Err_AngleY = s->Ref_Ang - s->kalAngleY_rad;                     /* L3940 */
}

static void Freerun(fw_state *s) /* L3943 */
{
    double KI = (double)s->KI, timeChange = (double)s->timeChange;
    if (s->cfg.comma_reading) {
        /* L3944-3945 as C parses them: the value of a comma expression is its right operand */
        s->Output_P_R = ((void)(4.097 * s->vel_Ang - 1), 9 * s->velAngle_Y - 34.33 * s->Err_AngleY);
    } else {
        s->Output_P_R = (4.097 * s->vel_Ang - 1.9 * s->velAngle_Y - 34.33 * s->Err_AngleY); /* L3944-3945 */
    }
    s->Output_P_L = (-4.117 * s->vel_Ang - 1.961 * s->velAngle_Y - 34.878 * s->Err_AngleY); /* L3946-3947 */
    if (s->cfg.comma_reading) {
        /* L3949-3950 as C parses them */
        s->Output_I_R = s->Output_I_R + ((void)(KI * -23.638 * s->Err_vel_Ang + KI * 20),
                                         347 * s->Err_AngleY) / timeChange;
    } else {
        s->Output_I_R = s->Output_I_R + (KI * -23.638 * s->Err_vel_Ang + KI * 20.347 * s->Err_AngleY)
                                            / timeChange; /* L3949-3950 */
    }
    s->Output_I_L = s->Output_I_L + (KI * 23.704 * s->Err_vel_Ang + KI * 20.969 * s->Err_AngleY)
                                        / timeChange; /* L3951-3952 */
    s->Output_R = constrain(-s->Output_P_R + s->Output_I_R, -25, 25); /* L3954 */
    s->Output_L = constrain(-s->Output_P_L + s->Output_I_L, -25, 25); /* L3959 */
    s->Output_R = map_double(s->Output_R, -25, 25, -255, 255);        /* L3961 */
    s->Output_L = map_double(s->Output_L, -25, 25, -255, 255);        /* L3962 */
}

/* Not the print: a design's u = -(K.x + Ki.xi) (the Python sampled law's order: u from xi, then
 * xi += (KI/150)*Ts*error, the print's ramp on the increments) in place of L3944-3952, so the rest
 * of the chain can be priced on a law that balances. Same clamp and mapping as L3954-3962. */
static void Freerun_design(fw_state *s)
{
    const fw_config *c = &s->cfg;
    double x[3], u[2], ramp = s->KI / 150.0;
    int i;
    x[0] = s->vel_Ang;
    x[1] = s->velAngle_Y;
    x[2] = s->kalAngleY_rad;
    for (i = 0; i < 2; ++i) {
        u[i] = -(c->K[i][0] * x[0] + c->K[i][1] * x[1] + c->K[i][2] * x[2]) - (c->Ki[i][0] * s->xi[0] + c->Ki[i][1] * s->xi[1]);
    }
    s->xi[0] += ramp * c->Ts * s->Err_vel_Ang;
    s->xi[1] += ramp * c->Ts * s->Err_AngleY;
    s->Output_R = constrain(u[0], -25, 25);
    s->Output_L = constrain(u[1], -25, 25);
    s->Output_R = map_double(s->Output_R, -25, 25, -255, 255);
    s->Output_L = map_double(s->Output_L, -25, 25, -255, 255);
}

/* L3965-3983: analogWrite(pin, constrain(abs(Output), 0, 255)); the value converts to an integer */
static void Output(const fw_state *s, fw_out *out)
{
    double a;
    out->command_R = s->Output_R;
    out->command_L = s->Output_L;
    a = constrain(ard_abs(s->Output_R), 0, 255);
    out->duty_R = (int)a;
    out->dir_R = s->Output_R >= 0 ? 1 : -1; /* L3967 / L3971 */
    a = constrain(ard_abs(s->Output_L), 0, 255);
    out->duty_L = (int)a;
    out->dir_L = s->Output_L >= 0 ? 1 : -1; /* L3975 / L3979 */
}

void fw_loop(fw_state *s, const fw_io *io, fw_out *out) /* L3615 */
{
    unsigned long now;
    Angulo(s, io);                                         /* L3617 */
    now = io->millis;                                      /* L3620 */
    s->timeChange = (unsigned long)(double)(now - s->lastTime); /* L3621 */
    if (s->timeChange >= 20) {                             /* L3623 */
        s->dpulse_R = (io->pulses_R - s->prevPulses_R);    /* L3624 */
        s->prevPulses_R = io->pulses_R;                    /* L3625 */
        s->dpulse_L = (io->pulses_L - s->prevPulses_L);    /* L3627 */
        s->prevPulses_L = io->pulses_L;                    /* L3628 */
        s->velocity_R = 2.30575 * s->dpulse_R / s->timeChange; /* L3632 */
        if (s->cfg.ideal_velocity) {
            s->velocity_R = io->v_R; /* ablation: the true wheel speed */
        }
        s->velocity_R_filt = 0.8682 * s->velocity_R_filt + 0.1318 * s->velocity_R; /* L3636 */
        s->velocity_L = 2.30575 * s->dpulse_L / s->timeChange; /* L3640 */
        if (s->cfg.ideal_velocity) {
            s->velocity_L = io->v_L;
        }
        s->velocity_L_filt = 0.8682 * s->velocity_L_filt + 0.1318 * s->velocity_L; /* L3644 */
        if (s->cfg.no_velocity_filter) {
            s->velocity_R_filt = s->velocity_R;
            s->velocity_L_filt = s->velocity_L;
        }
        s->vel_Long = (s->velocity_R_filt + s->velocity_L_filt) * 0.5;       /* L3648 */
        s->vel_Ang = (s->velocity_R_filt - s->velocity_L_filt) / (2 * 0.3);  /* L3652 */
        s->velAngle_Y = 1000 * (s->kalAngleY_rad - s->last_Angle_Y) / s->timeChange; /* L3656 */
        if (s->cfg.ideal_pitch_rate) {
            s->velAngle_Y = io->theta_rate; /* ablation: the true pitch rate */
        }
        s->last_Angle_Y = s->kalAngleY_rad; /* L3660 */
        if (s->KI < 150) {                  /* L3664 */
            s->KI++;
        } else {
            s->KI = 150;                    /* L3668 */
        }
        if (s->cfg.no_ki_ramp) {
            s->KI = 150;
        }
        s->lastTime = now;                  /* L3672 */
    }
    Erro(s, io);     /* L3680 */
    if (s->cfg.design_law) {
        Freerun_design(s);
    } else {
        Freerun(s);  /* L3684 */
    }
    Output(s, out);  /* L3688 */
}
