/* robtrack.compiled.closed_loop and robtrack.compiled.kernel in C: the closed loop's right-hand side, the sampled
 * law and the fixed-step RK4 loop with its events and recording policy, for the one variant the
 * #defines before these files name (MODE, the model's, observer's and law's functions). */

/* robtrack.compiled.closed_loop.closed_loop_rhs: dx/dt at (t, the stage state); 0 if M is not PD */
static int rt_closed_loop_rhs(double t, i64 load_index, const i64 *restrict lay,
                              const double *restrict par, double *restrict w, int mode) {
    const i64 x = S_X, dx = S_DX;
    for (int j = 0; j < N; j++) {
        w[O_Q + j] = w[x + j];
        w[O_DQ + j] = w[x + N + j];
    }
    if (w[O_LOAD_ROW] != load_index) {
        for (int k = 0; k < M_THETA; k++)
            w[O_THETA + k] = par[lay[L_THETA_TABLE] + load_index * M_THETA + k];
        for (int k = 0; k < 3 * N; k++)
            w[O_ALPHA + k] = par[lay[L_ALPHA_TABLE] + load_index * 3 * N + k];
        w[O_LOAD_ROW] = load_index;
    }
    if (w[O_SIGNAL_TIME] != t) {
        rt_desired_into(lay[L_N_TRAJ_TERMS], par, lay[L_TRAJ_OFFSET], lay[L_TRAJ_AMPLITUDE],
                        lay[L_TRAJ_FREQUENCY], lay[L_TRAJ_PHASE], lay[L_TRAJ_ONSET_RATE],
                        lay[L_TRAJ_ONSET_POWER], t, w, O_QD, O_DQD, O_DDQD);
        rt_disturbance_into(lay[L_N_DIST_TERMS], par, lay[L_DIST_TERMS], lay[L_DIST_MASK], t, w,
                            O_OMEGA);
        w[O_SIGNAL_TIME] = t;
    }
    if (mode == MODE_INPUTS_ONLY) return 1;
    if (mode != MODE_SAMPLED) {
        if (mode == MODE_SENSED) rt_measure_into(lay, par, w);
        for (int j = 0; j < N; j++) {
            w[O_E + j] = w[O_Q + j] - w[O_QD + j];
            w[O_DE + j] = w[O_DQ + j] - w[O_DQD + j];
        }
        OBSERVER_VELOCITY(par, lay[L_OBS_PARAMS], w, x + S_OBSERVER);
        CONTROL_LAW(lay, par, w, t, load_index, x + S_CONTROLLER, dx + S_CONTROLLER);
        if (mode == MODE_SENSED) {
            rt_saturate_torque(lay, par, w);
            for (int j = 0; j < N; j++) w[O_Q + j] = w[x + j];
        }
    }
    MODEL_INERTIA(w, O_Q, O_THETA, O_MASS, O_MODEL_AUX);
    MODEL_GRAVITY(w, O_Q, O_THETA, O_GRAVITY, O_MODEL_AUX);
    rt_friction(w, O_DQ, O_ALPHA, O_FRICTION);
    for (int i = 0; i < N; i++)
        w[O_RHS + i] = w[O_TAU + i] + w[O_OMEGA + i] - w[O_GRAVITY + i] - w[O_FRICTION + i];
    rt_coriolis_subtract(w, O_Q, O_DQ, O_THETA, O_CORIOLIS, O_RHS, O_MODEL_AUX);
    int ok = rt_solve_spd(w, O_MASS, O_RHS, O_DDQ);
    for (int j = 0; j < N; j++) {
        w[dx + j] = w[O_DQ + j];
        w[dx + N + j] = w[O_DDQ + j];
    }
    if (mode != MODE_SAMPLED)
        OBSERVER_RHS(par, lay[L_OBS_PARAMS], w, x + S_OBSERVER, dx + S_OBSERVER);
    return ok;
}

#if MODE == MODE_SAMPLED
/* robtrack.compiled.closed_loop.control_sample: the sampled law at t = sample · period */
static void rt_control_sample(double t, i64 load_index, const i64 *restrict lay,
                              const double *restrict par, double *restrict w, double *restrict x,
                              double period, i64 sample) {
    const i64 xs = S_X, dx = S_DX;
    if (sample > 0) {
        for (int i = S_OBSERVER; i < S_CONTROLLER; i++) w[xs + i] = x[i];
        OBSERVER_SAMPLE(par, lay[L_OBS_SAMPLED], w, xs + S_OBSERVER);
        for (int i = S_OBSERVER; i < S_CONTROLLER; i++) x[i] = w[xs + i];
        for (int i = S_CONTROLLER; i < S_DIM; i++) x[i] += period * w[dx + i];
    }
    for (int i = 0; i < S_DIM; i++) w[xs + i] = x[i];
    rt_closed_loop_rhs(t, load_index, lay, par, w, MODE_INPUTS_ONLY);
    rt_measurement_offset_into(lay, par, w, sample);
    rt_measure_into(lay, par, w);
    for (int j = 0; j < N; j++) {
        w[O_E + j] = w[O_Q + j] - w[O_QD + j];
        w[O_DE + j] = w[O_DQ + j] - w[O_DQD + j];
    }
    OBSERVER_VELOCITY(par, lay[L_OBS_PARAMS], w, xs + S_OBSERVER);
    CONTROL_LAW(lay, par, w, t, load_index, xs + S_CONTROLLER, dx + S_CONTROLLER);
    rt_actuate_sample(lay, par, w, sample);
}
#endif

/* robtrack.compiled.kernel.integrate: n_steps RK4 steps of dt from x (overwritten: the last state);
 * records into the caller's arrays of n_steps / stride + 2 rows (q̇_d too where desired_velocities
 * is not NULL: the summary's velocity error needs it, and numba's kernel does not record it);
 * returns the rows recorded and writes the steps done and the divergence code
 * (robtrack.compiled.kernel.DIVERGENCE_REASONS) */
i64 rt_integrate(double *restrict x, double *restrict increment, double dt, i64 n_steps,
                 i64 stride, i64 initial_load, const i64 *restrict switch_steps,
                 const i64 *restrict switch_loads, i64 n_switches, const i64 *restrict lay,
                 const double *restrict par, double *restrict w, const double *restrict bounds,
                 double *restrict times, double *restrict states, double *restrict desired,
                 double *restrict desired_velocities, double *restrict torques,
                 double *restrict disturbances, i64 *restrict loads, i64 *restrict result) {
    static const double c_nodes[4] = {0.0, 0.5, 0.5, 1.0};
    static const double a_sub[4] = {0.0, 0.5, 0.5, 1.0};
    static const double b_weights[4] = {1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0};
    const i64 moving = MODE == MODE_SAMPLED ? 2 * N : S_DIM;
    const i64 xs = S_X, dx = S_DX;
    const i64 sample_steps = lay[L_SAMPLE_STEPS];
    const double period = sample_steps * dt;
    const double position_bound = bounds[0], error_bound = bounds[1];
    const double torque_bound = bounds[2], estimate_bound = bounds[3];
    (void)period;
    i64 load = initial_load;
    i64 next_switch = 0;
    i64 i_rec = 0;
    i64 steps_done = 0;
    i64 reason = 0;
    for (i64 k = 0; k < n_steps + 1; k++) {
        double t = k * dt;
        while (next_switch < n_switches && switch_steps[next_switch] <= k) {
            load = switch_loads[next_switch];
            next_switch += 1;
        }
        i64 row = load - 1;
#if MODE == MODE_SENSED
        rt_measurement_offset_into(lay, par, w, k);
#elif MODE == MODE_SAMPLED
        if (k % sample_steps == 0) rt_control_sample(t, row, lay, par, w, x, period, k / sample_steps);
#endif
        for (int i = 0; i < S_DIM; i++) {
            w[xs + i] = x[i];
            increment[i] = 0.0;
        }
        for (int stage = 0; stage < 4; stage++) {
            double t_stage = c_nodes[stage] == 1.0 ? (k + 1) * dt : t + c_nodes[stage] * dt;
            if (!rt_closed_loop_rhs(t_stage, row, lay, par, w, MODE)) {
                reason = 2; /* MASS_NOT_PD */
                break;
            }
            if (stage == 0) {
                for (int i = 0; i < S_DIM; i++)
                    if (!isfinite(x[i])) reason = 1; /* NON_FINITE */
                if (reason == 0) {
                    for (int j = 0; j < N; j++) {
                        if (fabs(x[j]) > position_bound)
                            reason = 3; /* POSITION */
                        else if (fabs(x[j] - w[O_QD + j]) > error_bound)
                            reason = 4; /* ERROR */
                        else if (fabs(w[O_TAU + j]) > torque_bound)
                            reason = 5; /* TORQUE */
                    }
                    if (reason == 0)
                        for (int i = S_ESTIMATE; i < S_ESTIMATE + S_ESTIMATE_SIZE; i++)
                            if (fabs(x[i]) > estimate_bound) reason = 6; /* ESTIMATE */
                }
                if ((k % stride == 0 || reason != 0) && reason != 1) {
                    times[i_rec] = t;
                    for (int i = 0; i < S_DIM; i++) states[i_rec * S_DIM + i] = x[i];
                    for (int j = 0; j < N; j++) {
                        desired[i_rec * N + j] = w[O_QD + j];
                        torques[i_rec * N + j] = w[O_TAU + j];
                        disturbances[i_rec * N + j] = w[O_OMEGA + j];
                    }
                    /* the signals of time t: stage 0 evaluates them at t (or finds them cached
                     * from the same t), as rt_desired_into(t) would */
                    if (desired_velocities)
                        for (int j = 0; j < N; j++)
                            desired_velocities[i_rec * N + j] = w[O_DQD + j];
                    loads[i_rec] = load;
                    i_rec += 1;
                }
                if (k == n_steps || reason != 0) break;
            }
            double weight = b_weights[stage];
            if (stage + 1 < 4) {
                double advance = a_sub[stage + 1] * dt;
                for (i64 i = 0; i < moving; i++) {
                    increment[i] += weight * w[dx + i];
                    w[xs + i] = x[i] + advance * w[dx + i];
                }
            } else {
                for (i64 i = 0; i < moving; i++) increment[i] += weight * w[dx + i];
            }
        }
        if (k == n_steps || reason != 0) break;
        for (i64 i = 0; i < moving; i++) x[i] += dt * increment[i];
        steps_done = k + 1;
    }
    result[0] = steps_done;
    result[1] = reason;
    return i_rec;
}

/* One evaluation of each part, for the contract tests (robtrack.compiled.c_kernel.evaluate_*), on a
 * scratch the caller packed. */

void rt_probe_law(const i64 *restrict lay, const double *restrict par, double *restrict w,
                  double t, i64 load_index, i64 x, i64 dx) {
    CONTROL_LAW(lay, par, w, t, load_index, x, dx);
}

void rt_probe_observer(const double *restrict par, i64 prm, double *restrict w, i64 x, i64 dx) {
    OBSERVER_VELOCITY(par, prm, w, x);
    OBSERVER_RHS(par, prm, w, x, dx);
}

/* M, C, G, W = [Y, f] at (q, q̇, q̈) of w[q], w[dq], w[ddq], C q̇ subtracted from w[rhs], and
 * the adaptive laws' g = Wᵀ y, u = W g (y at w[y]) */
void rt_probe_model(double *restrict w, i64 q, i64 dq, i64 ddq, i64 theta, i64 mass, i64 cor,
                    i64 gravity, i64 regressor, i64 rhs, i64 y, i64 g, i64 u, i64 spare,
                    i64 aux) {
    MODEL_INERTIA(w, q, theta, mass, aux);
    MODEL_CORIOLIS(w, q, dq, theta, cor, aux);
    MODEL_GRAVITY(w, q, theta, gravity, aux);
    rt_full_regressor(w, q, dq, ddq, regressor, aux);
    rt_coriolis_subtract(w, q, dq, theta, spare, rhs, aux);
    rt_regressor_projection(w, q, dq, ddq, y, g, u, spare, aux);
}
