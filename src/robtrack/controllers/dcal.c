/* robtrack.controllers.dcal in C: DCAL without velocity measurements (Burg, Dawson &
 * Vedagarbha 1997), the same operations in the same order; ẽ = q_d − q = −e. */

enum { DCAL_K, DCAL_TORQUE_LIMIT, DCAL_STEP, DCAL_GAMMA_COUNT, DCAL_GAMMA };

/* robtrack.controllers.dcal.smooth_column: θ's columns and the viscous ones */
RT_INLINE int dcal_smooth_column(int c) { return c < M_THETA || (c - M_THETA) % 3 == 2; }

/* Γ of column c: its own, or the single value on the smooth columns and 0 elsewhere */
RT_INLINE double dcal_gamma(const double *restrict par, i64 prm, int per_column, int c) {
    if (per_column) return par[prm + DCAL_GAMMA + c];
    return dcal_smooth_column(c) ? par[prm + DCAL_GAMMA] : 0.0;
}

RT_INLINE void dcal_dcal(const i64 *restrict lay, const double *restrict par, double *restrict w,
                         double t, i64 load_index, i64 x, i64 dx) {
    i64 prm = lay[L_CTRL_PARAMS];
    double k = par[prm + DCAL_K], limit = par[prm + DCAL_TORQUE_LIMIT];
    double step = par[prm + DCAL_STEP];
    int per_column = par[prm + DCAL_GAMMA_COUNT] > 1.0;
    const i64 W = O_W, spare = O_W_SPARE, shifted = O_DESIRED_SHIFTED, rate = O_REGRESSOR_RATE;
    const i64 estimate = O_PARAMETER_ESTIMATE;
    /* Ẏ_dᵀ ẽ by a central difference; the step is the one the clock can represent */
    double later = t + step, earlier = t - step;
    for (int side = 0; side < 2; side++) {
        rt_desired_into(lay[L_N_TRAJ_TERMS], par, lay[L_TRAJ_OFFSET], lay[L_TRAJ_AMPLITUDE],
                        lay[L_TRAJ_FREQUENCY], lay[L_TRAJ_PHASE], lay[L_TRAJ_ONSET_RATE],
                        lay[L_TRAJ_ONSET_POWER], side == 0 ? later : earlier, w, shifted,
                        shifted + N, shifted + 2 * N);
        rt_full_regressor(w, shifted, shifted + N, shifted + 2 * N, spare, O_MODEL_AUX);
        for (int c = 0; c < P_REG; c++) {
            double acc = 0.0;
            for (int i = 0; i < N; i++) acc -= w[spare + i * P_REG + c] * w[O_E + i];
            if (side == 0)
                w[rate + c] = acc;
            else
                w[rate + c] = (w[rate + c] - acc) / (later - earlier);
        }
    }
    rt_full_regressor(w, O_QD, O_DQD, O_DDQD, W, O_MODEL_AUX);
    for (int c = 0; c < P_REG; c++) {
        double acc = 0.0;
        for (int i = 0; i < N; i++) acc -= w[W + i * P_REG + c] * w[O_E + i];
        double gamma = dcal_gamma(par, prm, per_column, c);
        w[estimate + c] = w[x + N + c] + gamma * acc;
    }
    for (int i = 0; i < N; i++) {
        double filtered = k * w[O_E + i] + w[x + i]; /* e_f = −K ẽ + p */
        double acc = 0.0;
        for (int c = 0; c < P_REG; c++) acc += w[W + i * P_REG + c] * w[estimate + c];
        w[O_TAU + i] = rt_saturate(acc - k * filtered - w[O_E + i], limit);
        w[dx + i] = -(k + 1.0) * w[x + i] - (k * k + 1.0) * w[O_E + i];
        w[O_FILTERED_SUM + i] = filtered - w[O_E + i]; /* ẽ + e_f */
    }
    for (int c = 0; c < P_REG; c++) {
        double acc = 0.0;
        for (int i = 0; i < N; i++) acc += w[W + i * P_REG + c] * w[O_FILTERED_SUM + i];
        double gamma = dcal_gamma(par, prm, per_column, c);
        w[dx + N + c] = gamma * (acc - w[rate + c]);
    }
}
