/* Multirotor plant: see plant.h. This mirrors studio/dynamics/kernel.py statement by
 * statement (same order of floating-point operations), so Co-Simulation results agree
 * with the Python plant to rounding. Compile with -ffp-contract=off (no fused multiply-add).
 */
#include <math.h>
#include <string.h>

#include "plant.h"

static int is_diagonal(const double *J) {
    return J[1] == 0.0 && J[2] == 0.0 && J[3] == 0.0 && J[5] == 0.0 && J[6] == 0.0 && J[7] == 0.0;
}

int plant_prepare(PlantParams *P) {
    const double *J = P->J;
    double c00 = J[4] * J[8] - J[5] * J[7];
    double c01 = J[5] * J[6] - J[3] * J[8];
    double c02 = J[3] * J[7] - J[4] * J[6];
    double det = J[0] * c00 + J[1] * c01 + J[2] * c02;
    int i, k;
    if (!(fabs(det) > 0.0) || !isfinite(det)) return 0;
    if (is_diagonal(J)) {  /* what LAPACK's LU inverse gives exactly for a diagonal J */
        memset(P->J_inv, 0, sizeof P->J_inv);
        P->J_inv[0] = 1.0 / J[0];
        P->J_inv[4] = 1.0 / J[4];
        P->J_inv[8] = 1.0 / J[8];
    } else {
        P->J_inv[0] = c00 / det;
        P->J_inv[1] = (J[2] * J[7] - J[1] * J[8]) / det;
        P->J_inv[2] = (J[1] * J[5] - J[2] * J[4]) / det;
        P->J_inv[3] = c01 / det;
        P->J_inv[4] = (J[0] * J[8] - J[2] * J[6]) / det;
        P->J_inv[5] = (J[2] * J[3] - J[0] * J[5]) / det;
        P->J_inv[6] = c02 / det;
        P->J_inv[7] = (J[1] * J[6] - J[0] * J[7]) / det;
        P->J_inv[8] = (J[0] * J[4] - J[1] * J[3]) / det;
    }
    /* studio.allocation.allocation_from_geometry: forces = b z; torques = (d q) z + p x forces */
    for (i = 0; i < N_ROTORS; ++i) {
        const double *z = P->axis[i], *p = P->pos[i];
        double f[3], dq = P->d * P->spin[i];
        for (k = 0; k < 3; ++k) f[k] = P->b * z[k];
        P->alloc[0][i] = f[0];
        P->alloc[1][i] = f[1];
        P->alloc[2][i] = f[2];
        P->alloc[3][i] = dq * z[0] + (p[1] * f[2] - p[2] * f[1]);
        P->alloc[4][i] = dq * z[1] + (p[2] * f[0] - p[0] * f[2]);
        P->alloc[5][i] = dq * z[2] + (p[0] * f[1] - p[1] * f[0]);
    }
    return 1;
}

static void quat_to_matrix(double qw, double qx, double qy, double qz, double r[3][3]) {
    r[0][0] = 1.0 - 2.0 * (qy * qy + qz * qz);
    r[0][1] = 2.0 * (qx * qy - qw * qz);
    r[0][2] = 2.0 * (qx * qz + qw * qy);
    r[1][0] = 2.0 * (qx * qy + qw * qz);
    r[1][1] = 1.0 - 2.0 * (qx * qx + qz * qz);
    r[1][2] = 2.0 * (qy * qz - qw * qx);
    r[2][0] = 2.0 * (qx * qz - qw * qy);
    r[2][1] = 2.0 * (qy * qz + qw * qx);
    r[2][2] = 1.0 - 2.0 * (qx * qx + qy * qy);
}

void plant_wrench(const PlantParams *P, const double *x, double *out) {
    int i, k;
    for (k = 0; k < 6; ++k) out[k] = 0.0;
    for (i = 0; i < N_ROTORS; ++i) {
        double s = x[13 + i] * x[13 + i];
        for (k = 0; k < 6; ++k) out[k] += P->alloc[k][i] * s;
    }
}

/* -w x h with h = J_r sum (-q_i Omega_i) z_i (studio.dynamics.kernel.gyro_torque) */
static void gyro_torque(const PlantParams *P, const double *x, double *out) {
    double hx = 0.0, hy = 0.0, hz = 0.0, p = x[10], q = x[11], r = x[12];
    int i;
    for (i = 0; i < N_ROTORS; ++i) {
        double c = -P->spin[i] * x[13 + i] * P->rotor_inertia;
        hx += c * P->axis[i][0];
        hy += c * P->axis[i][1];
        hz += c * P->axis[i][2];
    }
    out[0] = -(q * hz - r * hy);
    out[1] = -(r * hx - p * hz);
    out[2] = -(p * hy - q * hx);
}

void plant_derivative(const PlantParams *P, const double *x, const double *omega_cmd,
                      const double *dist, double *dx) {
    double w[6], r[3][3], tg[3];
    int i, k;
    /* 1. rotor lag toward the command clamped to [0, omega_max] */
    for (i = 0; i < N_ROTORS; ++i) {
        double c = omega_cmd[i];
        if (c < 0.0) c = 0.0;
        else if (c > P->omega_max) c = P->omega_max;
        dx[13 + i] = (c - x[13 + i]) / P->time_constant;
    }
    /* 2. rotor wrench A (Omega o Omega), body frame */
    plant_wrench(P, x, w);
    /* 3. attitude from the normalised quaternion */
    double qw = x[6], qx = x[7], qy = x[8], qz = x[9];
    double qn = sqrt(qw * qw + qx * qx + qy * qy + qz * qz);
    quat_to_matrix(qw / qn, qx / qn, qy / qn, qz / qn, r);
    /* 4. gravity and its torque about the body origin: P_C x R^T F_g */
    double fgz = -P->mass * P->gravity;
    double gbx = r[2][0] * fgz, gby = r[2][1] * fgz, gbz = r[2][2] * fgz;
    double tgx = P->cog[1] * gbz - P->cog[2] * gby;
    double tgy = P->cog[2] * gbx - P->cog[0] * gbz;
    double tgz = P->cog[0] * gby - P->cog[1] * gbx;
    /* 5. gyroscopic torque */
    gyro_torque(P, x, tg);
    /* 6. translational: v' = (F_g + R F_u + F_w) / m, F_w inertial */
    for (k = 0; k < 3; ++k) {
        double f = r[k][0] * w[0] + r[k][1] * w[1] + r[k][2] * w[2] + dist[k];
        if (k == 2) f += fgz;
        dx[k] = x[3 + k];
        dx[3 + k] = f / P->mass;
    }
    /* 7. rotational: w' = J^-1 (-w x Jw + tau_u + tau_g + tau_o + tau_w), tau_w body */
    double p = x[10], q = x[11], rr = x[12];
    const double *J = P->J, *Ji = P->J_inv;
    double jwx = J[0] * p + J[1] * q + J[2] * rr;
    double jwy = J[3] * p + J[4] * q + J[5] * rr;
    double jwz = J[6] * p + J[7] * q + J[8] * rr;
    double mx = -(q * jwz - rr * jwy) + w[3] + tgx + tg[0] + dist[3];
    double my = -(rr * jwx - p * jwz) + w[4] + tgy + tg[1] + dist[4];
    double mz = -(p * jwy - q * jwx) + w[5] + tgz + tg[2] + dist[5];
    for (k = 0; k < 3; ++k)
        dx[10 + k] = Ji[3 * k] * mx + Ji[3 * k + 1] * my + Ji[3 * k + 2] * mz;
    /* 8. quaternion kinematics q' = 1/2 q (x) (0, w) on the raw state quaternion */
    dx[6] = 0.5 * (-qx * p - qy * q - qz * rr);
    dx[7] = 0.5 * (qw * p + qy * rr - qz * q);
    dx[8] = 0.5 * (qw * q + qz * p - qx * rr);
    dx[9] = 0.5 * (qw * rr + qx * q - qy * p);
}

void plant_rk4_step(const PlantParams *P, double *x, const double *cmd,
                    const double *dist, double dt) {
    double k1[PLANT_NX], k2[PLANT_NX], k3[PLANT_NX], k4[PLANT_NX], xt[PLANT_NX];
    int j;
    plant_derivative(P, x, cmd, dist, k1);
    for (j = 0; j < PLANT_NX; ++j) xt[j] = x[j] + 0.5 * dt * k1[j];
    plant_derivative(P, xt, cmd, dist, k2);
    for (j = 0; j < PLANT_NX; ++j) xt[j] = x[j] + 0.5 * dt * k2[j];
    plant_derivative(P, xt, cmd, dist, k3);
    for (j = 0; j < PLANT_NX; ++j) xt[j] = x[j] + dt * k3[j];
    plant_derivative(P, xt, cmd, dist, k4);
    for (j = 0; j < PLANT_NX; ++j)
        x[j] = x[j] + (dt / 6.0) * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
    double qn = sqrt(x[6] * x[6] + x[7] * x[7] + x[8] * x[8] + x[9] * x[9]);
    for (j = 6; j < 10; ++j) x[j] = x[j] / qn;
    for (j = 13; j < PLANT_NX; ++j) {
        if (x[j] < 0.0) x[j] = 0.0;
        else if (x[j] > P->omega_max) x[j] = P->omega_max;
    }
}

void plant_euler(const double *x, double *rpy) {
    double r[3][3];
    double qw = x[6], qx = x[7], qy = x[8], qz = x[9];
    double qn = sqrt(qw * qw + qx * qx + qy * qy + qz * qz);
    quat_to_matrix(qw / qn, qx / qn, qy / qn, qz / qn, r);
    double s = -r[2][0];
    if (s > 1.0) s = 1.0;
    if (s < -1.0) s = -1.0;
    rpy[0] = atan2(r[2][1], r[2][2]);
    rpy[1] = asin(s);
    rpy[2] = atan2(r[1][0], r[0][0]);
}

void plant_initial_state(const double *pos, const double *vel, const double *rpy,
                         const double *rates, const double *omega, double *x) {
    double cr = cos(rpy[0] / 2), sr = sin(rpy[0] / 2);
    double cp = cos(rpy[1] / 2), sp = sin(rpy[1] / 2);
    double cy = cos(rpy[2] / 2), sy = sin(rpy[2] / 2);
    memcpy(x, pos, 3 * sizeof(double));
    memcpy(x + 3, vel, 3 * sizeof(double));
    x[6] = cr * cp * cy + sr * sp * sy;
    x[7] = sr * cp * cy - cr * sp * sy;
    x[8] = cr * sp * cy + sr * cp * sy;
    x[9] = cr * cp * sy - sr * sp * cy;
    memcpy(x + 10, rates, 3 * sizeof(double));
    memcpy(x + 13, omega, N_ROTORS * sizeof(double));
}
