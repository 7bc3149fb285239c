/* Multirotor plant (seed Eq 2.30-2.32): the same model, state layout, order of operations
 * and RK4 as the studio's Python plant (studio/dynamics/kernel.py and plant.py).
 * config.h (generated per design) defines N_ROTORS.
 *
 * State x (PLANT_NX = 13 + N_ROTORS):
 *   [0:3]  position, inertial frame z up (m)
 *   [3:6]  velocity, inertial frame (m/s)
 *   [6:10] attitude quaternion (w, x, y, z), body(FLU) -> inertial
 *   [10:13] body rates p, q, r (rad/s)
 *   [13:]  rotor speeds omega_i (rad/s)
 * Inputs: rotor speed commands (rad/s, N_ROTORS) and the disturbance wrench
 *   [Fx, Fy, Fz] inertial frame (N), [Mx, My, Mz] body frame (N.m).
 */
#ifndef STUDIO_PLANT_H
#define STUDIO_PLANT_H

#include "config.h"

#define PLANT_NX (13 + N_ROTORS)

typedef struct {
    double mass;                 /* kg */
    double J[9];                 /* row-major inertia (kg.m2) */
    double J_inv[9];             /* row-major inverse of J */
    double gravity;              /* m/s2 */
    double cog[3];               /* CoG offset, body FLU (m) */
    double b, d;                 /* thrust / drag coefficients */
    double omega_max;            /* rad/s */
    double time_constant;        /* s */
    double rotor_inertia;        /* kg.m2 */
    double pos[N_ROTORS][3];     /* rotor hub positions, body FLU (m) */
    double axis[N_ROTORS][3];    /* unit thrust axes, body FLU */
    double spin[N_ROTORS];       /* q_i: -1 CCW, +1 CW */
    double alloc[6][N_ROTORS];   /* A on squared speeds, built by plant_prepare */
} PlantParams;

/* Fill J_inv from J and the allocation A from b, d, positions, axes and spins
 * (A_i = [b z_i ; (d q_i) z_i + p_i x (b z_i)], as studio.allocation);
 * returns 0 when J is singular. */
int plant_prepare(PlantParams *P);

/* dx = f(x, u). */
void plant_derivative(const PlantParams *P, const double *x, const double *cmd,
                      const double *dist, double *dx);

/* One classical RK4 step of size h with inputs held; then the quaternion is renormalised
 * and rotor speeds are clamped to [0, omega_max]. */
void plant_rk4_step(const PlantParams *P, double *x, const double *cmd,
                    const double *dist, double h);

/* Rotor wrench A.(omega o omega) in the body frame: [Fx, Fy, Fz, Mx, My, Mz]. */
void plant_wrench(const PlantParams *P, const double *x, double *wrench);

/* ZYX Euler angles (roll, pitch, yaw) of the state's quaternion. */
void plant_euler(const double *x, double *rpy);

/* Initial state from position, velocity, ZYX Euler angles, rates and rotor speeds. */
void plant_initial_state(const double *pos, const double *vel, const double *rpy,
                         const double *rates, const double *omega, double *x);

#endif
