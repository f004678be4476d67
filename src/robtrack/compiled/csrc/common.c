/* robtrack's closed loop in C: the pieces every variant shares.
 *
 * A statement, operation for operation, of the compiled numba functions named in each comment
 * (same order of floating-point operations, so traces agree to the last bit where the libm
 * calls do). Every function works on the flat scratch w at offsets, as robtrack.compiled.layout says;
 * the offsets, sizes and kinds are the #defines robtrack.compiled.c_kernel writes before this file.
 * Nothing here is generated from user input: the translation unit is these files and numbers.
 */

/* clock_gettime (csrc/summary.c times each run of a batch) under -std=c99 */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdint.h>
#include <time.h>

typedef int64_t i64;

#define RT_INLINE static inline __attribute__((always_inline))
#define RT_PI 3.141592653589793

/* robtrack.models._shared.sign: sgn(x) with sgn(0) = 0 */
RT_INLINE double rt_sign(double x) {
    if (x > 0.0) return 1.0;
    if (x < 0.0) return -1.0;
    return 0.0;
}

/* robtrack.controllers.common.saturate */
RT_INLINE double rt_saturate(double value, double limit) {
    if (value > limit) return limit;
    if (value < -limit) return -limit;
    return value;
}

/* robtrack.models._shared.cos_sin_cached */
RT_INLINE void rt_cos_sin_cached(double *restrict w, double angle, i64 aux) {
    if (w[aux] != angle) {
        w[aux] = angle;
        w[aux + 1] = cos(angle);
        w[aux + 2] = sin(angle);
    }
}

/* robtrack.models._shared.symmetric_2x2 */
RT_INLINE void rt_symmetric_2x2(double *restrict w, i64 out, double d1, double d2, double o) {
    w[out] = d1;
    w[out + 1] = o;
    w[out + 2] = o;
    w[out + 3] = d2;
}

/* robtrack.models._shared.relative_coriolis: −coupling sin q2 [[q̇2, q̇1 + q̇2], [−q̇1, 0]] */
RT_INLINE void rt_relative_coriolis(double *restrict w, i64 dq, double coupling, double sine,
                                    i64 out) {
    double h = -coupling * sine;
    w[out] = h * w[dq + 1];
    w[out + 1] = h * (w[dq] + w[dq + 1]);
    w[out + 2] = -h * w[dq];
    w[out + 3] = 0.0;
}

/* robtrack.models._shared.subtract_product: w[out] -= A v */
RT_INLINE void rt_subtract_product(double *restrict w, i64 matrix, i64 vector, i64 out) {
    for (int i = 0; i < N; i++) {
        double acc = w[out + i];
        for (int j = 0; j < N; j++) acc -= w[matrix + i * N + j] * w[vector + j];
        w[out + i] = acc;
    }
}

/* robtrack.compiled.dynamics.friction: F(q̇) of eq. (2) */
RT_INLINE void rt_friction(double *restrict w, i64 dq, i64 alpha, i64 out) {
    for (int j = 0; j < N; j++) {
        double a = fabs(w[dq + j]);
        w[out + j] = rt_sign(w[dq + j])
                     * (w[alpha + 3 * j] - w[alpha + 3 * j + 1] * sqrt(a) + w[alpha + 3 * j + 2] * a);
    }
}

/* robtrack.models._shared.friction_regressor: f(q̇) into columns m … m + 3n − 1 of W */
RT_INLINE void rt_friction_regressor(double *restrict w, i64 dq, i64 out) {
    for (int i = 0; i < N; i++) {
        i64 row = out + i * P_REG + M_THETA;
        for (int k = 0; k < 3 * N; k++) w[row + k] = 0.0;
        double a = fabs(w[dq + i]);
        double s = rt_sign(w[dq + i]);
        w[row + 3 * i] = s;
        w[row + 3 * i + 1] = -s * sqrt(a);
        w[row + 3 * i + 2] = s * a;
    }
}

/* robtrack.models._shared.project_through: g = Wᵀ y, u = W g */
RT_INLINE void rt_project_through(double *restrict w, i64 W, i64 y, i64 g, i64 u) {
    for (int k = 0; k < P_REG; k++) {
        double acc = 0.0;
        for (int j = 0; j < N; j++) acc += w[W + j * P_REG + k] * w[y + j];
        w[g + k] = acc;
    }
    for (int j = 0; j < N; j++) {
        double acc = 0.0;
        for (int k = 0; k < P_REG; k++) acc += w[W + j * P_REG + k] * w[g + k];
        w[u + j] = acc;
    }
}

/* robtrack.compiled.dynamics.solve_spd: A x = b by LDLᵀ in place; 0 if A is not positive definite */
RT_INLINE int rt_solve_spd(double *restrict w, i64 a, i64 b, i64 out) {
    for (int j = 0; j < N; j++) {
        double d = w[a + j * N + j];
        for (int k = 0; k < j; k++) {
            double ljk = w[a + j * N + k];
            d -= ljk * ljk * w[a + k * N + k];
        }
        if (!(d > 0.0)) return 0;
        w[a + j * N + j] = d;
        double inv_d = 1.0 / d;
        for (int i = j + 1; i < N; i++) {
            double s = w[a + i * N + j];
            for (int k = 0; k < j; k++) s -= w[a + i * N + k] * w[a + j * N + k] * w[a + k * N + k];
            w[a + i * N + j] = s * inv_d;
        }
    }
    for (int i = 0; i < N; i++) {
        double s = w[b + i];
        for (int k = 0; k < i; k++) s -= w[a + i * N + k] * w[out + k];
        w[out + i] = s;
    }
    for (int i = 0; i < N; i++) w[out + i] /= w[a + i * N + i];
    for (int i = N - 1; i >= 0; i--) {
        double s = w[out + i];
        for (int k = i + 1; k < N; k++) s -= w[a + k * N + i] * w[out + k];
        w[out + i] = s;
    }
    return 1;
}

/* a ramped term a sin(ω t + φ)(1 − exp(−c t^k)) added into q_d, q̇_d, q̈_d by the product rule;
 * kept out of line so that the plain sines' loop, the only one most variants run, stays as
 * small as it was before the kind existed */
static void __attribute__((noinline))
rt_ramped_term(double amp, double omega, double arg, double s, double rate, double power,
               double t, double *restrict pos, double *restrict vel, double *restrict acc) {
    double c = cos(arg);
    double decay = exp(-rate * pow(t, power));
    double ramp = 1.0 - decay;
    double d_ramp = rate * power * pow(t, power - 1.0) * decay;
    double curvature = (power - 1.0) * pow(t, power - 2.0);
    curvature -= rate * power * pow(t, 2.0 * power - 2.0);
    double dd_ramp = rate * power * decay * curvature;
    *pos += amp * s * ramp;
    *vel += amp * (omega * c * ramp + s * d_ramp);
    *acc += amp * (-omega * omega * s * ramp + 2.0 * omega * c * d_ramp + s * dd_ramp);
}

/* robtrack.signals.desired_into: q_d, q̇_d, q̈_d at t */
RT_INLINE void rt_desired_into(i64 n_terms, const double *restrict par, i64 offset,
                               i64 amplitude, i64 frequency, i64 phase, i64 onset_rate,
                               i64 onset_power, double t, double *restrict w, i64 qd, i64 dqd,
                               i64 ddqd) {
    for (int j = 0; j < N; j++) {
        double pos = par[offset + j];
        double vel = 0.0;
        double acc = 0.0;
        for (i64 k = 0; k < n_terms; k++) {
            i64 i = j * n_terms + k;
            double amp = par[amplitude + i];
            double omega = par[frequency + i];
            double arg = omega * t + par[phase + i];
            double s = sin(arg);
            double rate = par[onset_rate + i];
            if (rate == 0.0) {
                pos += amp * s;
                vel += amp * omega * cos(arg);
                acc -= amp * omega * omega * s;
            } else {
                rt_ramped_term(amp, omega, arg, s, rate, par[onset_power + i], t, &pos, &vel,
                               &acc);
            }
        }
        w[qd + j] = pos;
        w[dqd + j] = vel;
        w[ddqd + j] = acc;
    }
}

/* robtrack.signals.disturbance_into: ω(t) */
RT_INLINE void rt_disturbance_into(i64 n_terms, const double *restrict par, i64 terms, i64 mask,
                                   double t, double *restrict w, i64 out) {
    for (int j = 0; j < N; j++) w[out + j] = 0.0;
    for (i64 k = 0; k < n_terms; k++) {
        i64 row = terms + DIST_ROW_SIZE * k;
        double kind = par[row];
        double s = sin(par[row + 4] * t + par[row + 5]);
        double value;
        if (kind == SQUARE_TERM)
            value = par[row + 1] + par[row + 2] * (s > 0.0 ? 1.0 : (s < 0.0 ? -1.0 : 0.0));
        else
            value = par[row + 1] + par[row + 2] * exp(-par[row + 3] * t) * s;
        for (int j = 0; j < N; j++) w[out + j] += par[mask + k * N + j] * value;
    }
}

/* robtrack.sensing.splitmix64 and standard_normal: the counter-based measurement noise */
RT_INLINE uint64_t rt_splitmix64(uint64_t key, uint64_t index) {
    uint64_t z = key + (index + 1u) * 0x9E3779B97F4A7C15ull;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

RT_INLINE double rt_standard_normal(i64 key, i64 counter) {
    const double scale = 1.0 / 9007199254740992.0;
    double u1 = ((double)(rt_splitmix64((uint64_t)key, (uint64_t)(2 * counter)) >> 11) + 1.0) * scale;
    double u2 = (double)(rt_splitmix64((uint64_t)key, (uint64_t)(2 * counter + 1)) >> 11) * scale;
    return sqrt(-2.0 * log(u1)) * cos(2.0 * RT_PI * u2);
}

/* robtrack.sensing.quantize */
RT_INLINE double rt_quantize(double value, double quantum) {
    if (quantum == 0.0) return value;
    return quantum * floor(value / quantum + 0.5);
}

/* robtrack.sensing.measurement_offset_into: b + σ ν of draw `counter` */
RT_INLINE void rt_measurement_offset_into(const i64 *restrict lay, const double *restrict par,
                                          double *restrict w, i64 counter) {
    i64 prm = lay[L_SENSING];
    double std = par[prm + SENSING_NOISE_STD];
    i64 key = lay[L_NOISE_KEY];
    for (int j = 0; j < N; j++) {
        double offset = par[prm + SENSING_BIAS + j];
        if (std != 0.0) offset += std * rt_standard_normal(key, counter * N + j);
        w[O_MEASUREMENT_OFFSET + j] = offset;
    }
}

/* robtrack.sensing.measure_into: Q := Q_Δ(q) + b + ν */
RT_INLINE void rt_measure_into(const i64 *restrict lay, const double *restrict par,
                               double *restrict w) {
    double quantum = par[lay[L_SENSING] + SENSING_RESOLUTION];
    for (int j = 0; j < N; j++)
        w[O_Q + j] = rt_quantize(w[O_Q + j], quantum) + w[O_MEASUREMENT_OFFSET + j];
}

/* robtrack.sensing.saturate_torque */
RT_INLINE void rt_saturate_torque(const i64 *restrict lay, const double *restrict par,
                                  double *restrict w) {
    i64 limits = lay[L_SENSING] + SENSING_BIAS + N;
    for (int j = 0; j < N; j++) {
        double limit = par[limits + j];
        if (w[O_TAU + j] > limit)
            w[O_TAU + j] = limit;
        else if (w[O_TAU + j] < -limit)
            w[O_TAU + j] = -limit;
    }
}

/* robtrack.sensing.actuate_sample: delay line, rate and torque limits */
RT_INLINE void rt_actuate_sample(const i64 *restrict lay, const double *restrict par,
                                 double *restrict w, i64 sample) {
    i64 delay = lay[L_DELAY];
    i64 ring = lay[L_ACTUATOR_BUFFER];
    i64 last = ring + (delay + 1) * N;
    i64 rates = lay[L_SENSING] + SENSING_BIAS + 2 * N;
    i64 slot = sample % (delay + 1);
    for (int j = 0; j < N; j++) w[ring + slot * N + j] = w[O_TAU + j];
    for (int j = 0; j < N; j++) {
        double command = 0.0;
        if (sample >= delay) command = w[ring + ((sample - delay) % (delay + 1)) * N + j];
        double step = par[rates + j];
        double change = command - w[last + j];
        if (change > step)
            command = w[last + j] + step;
        else if (change < -step)
            command = w[last + j] - step;
        w[O_TAU + j] = command;
    }
    rt_saturate_torque(lay, par, w);
    for (int j = 0; j < N; j++) w[last + j] = w[O_TAU + j];
}
