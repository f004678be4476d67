/* robtrack.metrics.summarize and robtrack.drift in C: a run's summary from the samples the
 * kernel recorded, into one row (robtrack.compiled.summary_layout's R_* offsets), and
 * rt_run_batch, many runs and their summaries in one call (robtrack.evaluation).
 *
 * Every quantity is the Python statement's, on the same samples, windows and index rules; only
 * the order of the sums differs (numpy sums pairwise, np.polyfit fits by SVD), so the numbers
 * agree to round-off, not bit for bit (tests/test_evaluation.py states the tolerance). The
 * chattering periodogram is not here: its FFT runs over a whole batch in numpy. */

/* the drift constants, as robtrack.evaluation passes them (robtrack.drift's, in this order) */
enum { DC_RATE, DC_MIN_GROWTH, DC_MIN_WINDOW, DC_MAX_WINDOWS, DC_FLOORS,
       DC_CHECKS = DC_FLOORS + R_QUANTITIES, DC_SIZE = DC_CHECKS + 2 };

/* the first index with t[i] >= value (np.searchsorted, side="left") */
static i64 rt_search_left(const double *restrict t, i64 count, double value) {
    i64 lo = 0, hi = count;
    while (lo < hi) {
        i64 mid = lo + (hi - lo) / 2;
        if (t[mid] < value) lo = mid + 1; else hi = mid;
    }
    return lo;
}

/* the first index with t[i] > value (side="right") */
static i64 rt_search_right(const double *restrict t, i64 count, double value) {
    i64 lo = 0, hi = count;
    while (lo < hi) {
        i64 mid = lo + (hi - lo) / 2;
        if (t[mid] <= value) lo = mid + 1; else hi = mid;
    }
    return lo;
}

/* the least-squares slope of y against x (np.polyfit(x, y, 1)[0]); NaN for fewer than 2 */
static double rt_slope(const double *restrict x, const double *restrict y, i64 count) {
    if (count < 2) return NAN;
    double mx = 0.0, my = 0.0;
    for (i64 i = 0; i < count; i++) {
        mx += x[i];
        my += y[i];
    }
    mx /= count;
    my /= count;
    double sxy = 0.0, sxx = 0.0;
    for (i64 i = 0; i < count; i++) {
        sxy += (x[i] - mx) * (y[i] - my);
        sxx += (x[i] - mx) * (x[i] - mx);
    }
    return sxx > 0.0 ? sxy / sxx : NAN;
}

/* robtrack.drift.growth_rate: (rate [1/s], relative growth) of an envelope's windows */
static void rt_growth_rate(const double *restrict mids, const double *restrict envelope,
                           i64 count, double floor, double *rate, double *growth) {
    double x[R_MAX_WINDOWS], y[R_MAX_WINDOWS];
    i64 kept = 0;
    double top = -INFINITY;
    for (i64 i = 0; i < count; i++)
        if (isfinite(envelope[i])) {
            x[kept] = mids[i];
            y[kept] = envelope[i];
            if (y[kept] > top) top = y[kept];
            kept++;
        }
    if (kept < 2) {
        *rate = *growth = NAN;
        return;
    }
    if (top < floor) {
        *rate = *growth = 0.0;
        return;
    }
    double last = x[kept - 1], first = x[0];
    for (i64 i = 0; i < kept; i++) {
        x[i] -= last;
        y[i] = log(y[i] > floor ? y[i] : floor);
    }
    *rate = rt_slope(x, y, kept);
    *growth = expm1(*rate * (last - first));
}

/* robtrack.drift._single_horizon over the first `count` samples, ending at t_end: the verdict
 * code; with `row`, the window length, rates, growth flags, mid-times and envelopes too */
static int rt_single_horizon(const double *restrict t, i64 count,
                             const double *restrict worst, i64 stride, double transient,
                             double t_end, int diverged, const double *restrict dc,
                             double *restrict row) {
    double start = transient < t_end ? transient : t_end;
    double span = t_end - start;
    double length = span / dc[DC_MAX_WINDOWS];
    if (length < dc[DC_MIN_WINDOW]) length = dc[DC_MIN_WINDOW];
    i64 windows = (i64)floor(span / length + 1e-9);
    if (windows < 0) windows = 0;
    if (windows > R_MAX_WINDOWS) windows = R_MAX_WINDOWS; /* cannot happen: span / length <= 12 */
    double mids[R_MAX_WINDOWS], envelopes[R_QUANTITIES][R_MAX_WINDOWS];
    i64 cut[R_MAX_WINDOWS + 1];
    double edges[R_MAX_WINDOWS + 1];
    for (i64 i = 0; i <= windows && windows > 0; i++) {
        edges[i] = t_end - length * (double)(windows - i);
        cut[i] = i == windows ? count : rt_search_left(t, count, edges[i]);
    }
    for (i64 i = 0; i < windows; i++) {
        mids[i] = 0.5 * (edges[i] + edges[i + 1]);
        for (int q = 0; q < R_QUANTITIES; q++) {
            const double *values = worst + q * stride;
            double top = -INFINITY;
            if (cut[i + 1] <= cut[i]) {
                top = NAN; /* an empty window */
            } else {
                for (i64 k = cut[i]; k < cut[i + 1]; k++)
                    if (values[k] > top || isnan(values[k])) top = values[k];
            }
            envelopes[q][i] = top;
        }
    }
    /* the last third of the judged span, but at least two windows */
    i64 first = windows;
    for (i64 i = 0; i < windows; i++)
        if (mids[i] >= t_end - span / 3.0) {
            first = i;
            break;
        }
    if (windows - first < 2) first = windows >= 2 ? windows - 2 : 0;
    int growing = 0, undetermined = windows < 2;
    double rates[R_QUANTITIES], flags[R_QUANTITIES];
    for (int q = 0; q < R_QUANTITIES; q++) {
        double rate, growth;
        rt_growth_rate(mids + first, envelopes[q] + first, windows - first, dc[DC_FLOORS + q],
                       &rate, &growth);
        rates[q] = rate;
        flags[q] = rate > dc[DC_RATE] && growth > dc[DC_MIN_GROWTH];
        if (flags[q]) growing = 1;
        if (isnan(rate)) undetermined = 1;
    }
    if (row) {
        row[R_DRIFT_WINDOWS] = (double)windows;
        row[R_DRIFT_WINDOW_S] = windows > 0 ? length : NAN;
        for (int q = 0; q < R_QUANTITIES; q++) {
            row[R_DRIFT_RATES + q] = rates[q];
            row[R_DRIFT_GROWING + q] = flags[q];
            for (i64 i = 0; i < R_MAX_WINDOWS; i++)
                row[R_DRIFT_ENVELOPES + q * R_MAX_WINDOWS + i] = i < windows ? envelopes[q][i]
                                                                             : NAN;
        }
        for (i64 i = 0; i < R_MAX_WINDOWS; i++) row[R_DRIFT_MIDS + i] = i < windows ? mids[i] : NAN;
    }
    if (diverged) return V_DIVERGED;
    if (undetermined) return V_UNDETERMINED;
    return growing ? V_DRIFTING : V_SETTLED;
}

/* robtrack.drift.drift_summary's verdict: the horizon's, unless its shorter checks disagree */
static int rt_drift_verdict(const double *restrict t, i64 count, const double *restrict worst,
                            i64 stride, double transient, double t_end, int diverged,
                            const double *restrict dc, double *restrict row) {
    int verdict = rt_single_horizon(t, count, worst, stride, transient, t_end, diverged, dc, row);
    if (row)
        for (int c = 0; c < 2; c++) row[R_DRIFT_CHECKS + c] = -1.0;
    if (verdict != V_SETTLED && verdict != V_DRIFTING) return verdict;
    int disagree = 0;
    for (int c = 0; c < 2; c++) {
        double horizon = t_end * dc[DC_CHECKS + c];
        i64 stop = rt_search_right(t, count, horizon);
        int check = rt_single_horizon(t, stop, worst, stride, transient, horizon, 0, dc, NULL);
        if (row) row[R_DRIFT_CHECKS + c] = check;
        if (check != verdict) disagree = 1;
    }
    return disagree ? V_BORDERLINE : verdict;
}

static double rt_rms_sum(double sum, i64 count) { return count > 0 ? sqrt(sum / count) : NAN; }

/* the summary of one recorded run into row; worst is 6 × stride doubles of scratch */
static void rt_summarize(const double *restrict times, const double *restrict states,
                         const double *restrict desired, const double *restrict velocities,
                         const double *restrict torques, i64 count, i64 steps, i64 reason,
                         double dt, const double *restrict settings,
                         const double *restrict dc, const i64 *restrict switch_steps,
                         i64 n_switches, double *restrict worst, i64 stride,
                         double *restrict row) {
    const double t_end = steps * dt;
    const int diverged = reason != 0;
    const double final_window = settings[0], transient = settings[1];
    for (i64 k = 0; k < R_WIDTH; k++) row[k] = NAN;
    row[R_STEPS] = (double)steps;
    row[R_REASON] = (double)reason;
    row[R_RECORDS] = (double)count;
    i64 reached = 0;
    for (i64 s = 0; s < n_switches; s++)
        if (switch_steps[s] <= steps) reached++;
    row[R_SWITCHES] = (double)reached;
    const i64 final = rt_search_left(times, count, t_end - final_window - 1e-12);
    const i64 late = rt_search_left(times, count, transient);
    const i64 steady_stop = diverged && count ? count - 1 : count;
    row[R_STEADY_START] = (double)late;
    row[R_STEADY_STOP] = (double)steady_stop;
    if (steady_stop > late) {
        row[R_STEADY_SPAN] = times[late];
        row[R_STEADY_SPAN + 1] = times[steady_stop - 1];
    }
    if (count > 0) {
        double covered = t_end - times[0];
        row[R_FINAL_WINDOW_S] = final_window < covered ? final_window : covered;
    } else {
        row[R_FINAL_WINDOW_S] = 0.0;
    }
    double *w_error = worst, *w_torque = worst + stride, *w_estimate = worst + 2 * stride,
           *w_velocity = worst + 3 * stride;
    double e_all[N], e_final[N], e_transient[N], e_max_final[N];
    double tau_sq[N], tau_peak[N], tau_min[N], tau_max[N], late_min[N], late_max[N];
    double variation[N], velocity_late[N];
    for (int j = 0; j < N; j++) {
        e_all[j] = e_final[j] = e_transient[j] = tau_sq[j] = variation[j] = 0.0;
        velocity_late[j] = 0.0;
        e_max_final[j] = tau_peak[j] = -INFINITY;
        tau_min[j] = late_min[j] = INFINITY;
        tau_max[j] = late_max[j] = -INFINITY;
    }
    for (i64 i = 0; i < count; i++) {
        const double *x = states + i * S_DIM;
        double e_worst = 0.0, tau_worst = 0.0, velocity_worst = 0.0;
        for (int j = 0; j < N; j++) {
            double e = x[j] - desired[i * N + j];
            double tau = torques[i * N + j];
            double velocity = x[S_OBSERVER + N + j] - (x[N + j] - velocities[i * N + j]);
            double ae = fabs(e), at = fabs(tau), av = fabs(velocity);
            /* np.maximum over the joints: NaN wins */
            if (j == 0 || ae > e_worst || isnan(ae)) e_worst = ae;
            if (j == 0 || at > tau_worst || isnan(at)) tau_worst = at;
            if (j == 0 || av > velocity_worst || isnan(av)) velocity_worst = av;
            e_all[j] += e * e;
            if (i < late) e_transient[j] += e * e;
            if (i >= final) {
                e_final[j] += e * e;
                if (ae > e_max_final[j]) e_max_final[j] = ae;
            }
            tau_sq[j] += tau * tau;
            if (at > tau_peak[j]) tau_peak[j] = at;
            if (tau < tau_min[j]) tau_min[j] = tau;
            if (tau > tau_max[j]) tau_max[j] = tau;
            if (i >= late) {
                if (tau < late_min[j]) late_min[j] = tau;
                if (tau > late_max[j]) late_max[j] = tau;
                velocity_late[j] += velocity * velocity;
                if (i + 1 < steady_stop) variation[j] += fabs(torques[(i + 1) * N + j] - tau);
            }
        }
        w_error[i] = e_worst;
        w_torque[i] = tau_worst;
        w_velocity[i] = velocity_worst;
        double estimate = 0.0;
        if (S_ESTIMATE_SIZE == 1) {
            estimate = x[S_ESTIMATE];
        } else if (S_ESTIMATE_SIZE > 1) {
            estimate = fabs(x[S_ESTIMATE]);
            for (int k = 1; k < S_ESTIMATE_SIZE; k++)
                if (fabs(x[S_ESTIMATE + k]) > estimate) estimate = fabs(x[S_ESTIMATE + k]);
        }
        w_estimate[i] = estimate; /* the estimate itself here; |.| below, after its uses */
    }
    const i64 n_final = count - final, n_late = count - late, n_steady = steady_stop - late;
    for (int j = 0; j < N; j++) {
        row[R_RMS_ERROR + j] = rt_rms_sum(e_all[j], count);
        row[R_RMS_ERROR_FINAL + j] = rt_rms_sum(e_final[j], n_final);
        row[R_RMS_ERROR_TRANSIENT + j] = rt_rms_sum(e_transient[j], late);
        row[R_MAX_ABS_ERROR_FINAL + j] = n_final > 0 ? e_max_final[j] : NAN;
        row[R_PEAK_TORQUE + j] = count > 0 ? tau_peak[j] : NAN;
        row[R_RMS_TORQUE + j] = rt_rms_sum(tau_sq[j], count);
        row[R_TORQUE_RANGE + j] = count > 0 ? tau_max[j] - tau_min[j] : NAN;
        row[R_TORQUE_RANGE_AFTER_TRANSIENT + j] = n_late > 0 ? late_max[j] - late_min[j] : NAN;
        row[R_VELOCITY_ESTIMATE_ERROR_RMS + j] = rt_rms_sum(velocity_late[j], n_late);
        double duration = n_steady >= 2 ? times[steady_stop - 1] - times[late] : 0.0;
        row[R_TORQUE_VARIATION_RATE + j] = n_steady >= 2 && duration != 0.0
                                               ? variation[j] / duration : NAN;
    }
    /* the best window: min over t of max over [t − window, t] of the worst joint's |e| */
    if (count >= 2 && !(times[count - 1] - times[0] < final_window)) {
        i64 width = (i64)nearbyint(final_window / (times[1] - times[0])) + 1;
        if (width < 1) width = 1;
        /* van Herk–Gil–Werman, as robtrack.metrics.window_maxima: running maxima within
         * blocks of width, forwards and backwards (fmax: NaN ignored), in the spare scratch */
        double *prefix = worst + 4 * stride, *suffix = worst + 5 * stride;
        for (i64 i = 0; i < count; i++)
            prefix[i] = i % width == 0 ? w_error[i] : fmax(prefix[i - 1], w_error[i]);
        for (i64 i = count - 1; i >= 0; i--)
            suffix[i] = (i + 1) % width == 0 || i == count - 1 ? w_error[i]
                                                              : fmax(suffix[i + 1], w_error[i]);
        double best = INFINITY;
        i64 best_at = -1;
        for (i64 b = 0; b + width <= count; b++) {
            double top = fmax(suffix[b], prefix[b + width - 1]);
            if (best_at < 0 || top < best) {
                best = top;
                best_at = b;
            }
        }
        if (best_at >= 0) {
            row[R_BEST_WINDOW_ERROR] = best;
            row[R_BEST_WINDOW_END] = times[best_at + width - 1];
        }
    }
    if (count > 0) {
        row[R_FINAL_ESTIMATE] = w_estimate[count - 1];
        const double *last = states + (count - 1) * S_DIM;
        for (int j = 0; j < N; j++) {
            row[R_LAST_Q + j] = last[j];
            row[R_LAST_E + j] = last[j] - desired[(count - 1) * N + j];
            row[R_LAST_TAU + j] = torques[(count - 1) * N + j];
        }
        row[R_LAST_ESTIMATE] = w_estimate[count - 1];
    }
    /* the estimate's slope over the final window, against t − t_last (the best window's
     * scratch, free again, holds those times) */
    if (n_final >= 2 && times[count - 1] != times[final]) {
        double *shifted = worst + 4 * stride;
        for (i64 i = final; i < count; i++) shifted[i - final] = times[i] - times[count - 1];
        row[R_ESTIMATE_SLOPE_FINAL] = rt_slope(shifted, w_estimate + final, n_final);
    }
    for (i64 i = 0; i < count; i++) w_estimate[i] = fabs(w_estimate[i]);
    /* drift: the run's verdict, then the verdicts at the settings' shorter horizons */
    row[R_DRIFT_VERDICT] = rt_drift_verdict(times, count, worst, stride, transient, t_end,
                                            diverged, dc, row);
    const i64 horizons = (i64)settings[2];
    for (i64 h = 0; h < horizons && h < R_MAX_HORIZONS; h++) {
        double horizon = settings[3 + h];
        if (diverged && t_end <= horizon) {
            row[R_VERDICT_AT + h] = V_DIVERGED;
        } else if (horizon <= t_end + 1e-9) {
            i64 stop = rt_search_right(times, count, horizon);
            row[R_VERDICT_AT + h] = rt_drift_verdict(times, stop, worst, stride, transient,
                                                     horizon, 0, dc, NULL);
        } else {
            row[R_VERDICT_AT + h] = -1.0;
        }
    }
}

/* Runs and summarises `runs` runs of this variant in one call. Run r's inputs are at the given
 * offsets into the concatenated arrays: its state x0 (S_DIM doubles, stepped in place), layout,
 * parameters, scratch (stepped in place), bounds (4), switching arrays and summary settings;
 * per run dt, n_steps and stride. The recording buffers (times, states, desired, velocities,
 * disturbances, loads: n_rec rows each) are shared, the torques have n_rec rows per run (the periodogram
 * reads them afterwards) and worst holds 6 × n_rec doubles. Where curve_strides[r] > 0, run r's
 * curve (robtrack.batch's curve.npy: t and ‖e‖ at every curve_strides[r]-th sample) goes into
 * its curve_rows × 2 doubles of curves. Returns the runs done. */
i64 rt_run_batch(i64 runs, double *restrict x0s, const double *restrict dts,
                 const i64 *restrict n_steps, const i64 *restrict strides,
                 const i64 *restrict initial_loads, const i64 *restrict switch_steps,
                 const i64 *restrict switch_loads, const i64 *restrict switch_offsets,
                 const i64 *restrict lays, const i64 *restrict lay_offsets,
                 const double *restrict pars, const i64 *restrict par_offsets,
                 double *restrict ws, const i64 *restrict w_offsets,
                 const double *restrict bounds, const double *restrict settings,
                 const double *restrict dc, i64 n_rec, double *restrict increment,
                 double *restrict times, double *restrict states, double *restrict desired,
                 double *restrict velocities, double *restrict torques,
                 double *restrict disturbances, i64 *restrict loads, double *restrict worst,
                 double *restrict rows, const i64 *restrict curve_strides, i64 curve_rows,
                 double *restrict curves) {
    for (i64 r = 0; r < runs; r++) {
        i64 result[2] = {0, 0};
        const i64 s0 = switch_offsets[r], n_switches = switch_offsets[r + 1] - s0;
        const i64 *lay = lays + lay_offsets[r];
        const double *par = pars + par_offsets[r];
        double *tau = torques + r * n_rec * N;
        struct timespec started, ended;
        clock_gettime(CLOCK_MONOTONIC, &started);
        i64 count = rt_integrate(x0s + r * S_DIM, increment, dts[r], n_steps[r], strides[r],
                                 initial_loads[r], switch_steps + s0, switch_loads + s0,
                                 n_switches, lay, par, ws + w_offsets[r], bounds + 4 * r, times,
                                 states, desired, velocities, tau, disturbances, loads, result);
        clock_gettime(CLOCK_MONOTONIC, &ended);
        rt_summarize(times, states, desired, velocities, tau, count, result[0], result[1], dts[r],
                     settings + r * (3 + R_MAX_HORIZONS), dc, switch_steps + s0, n_switches,
                     worst, n_rec, rows + r * R_WIDTH);
        const i64 every = curve_strides[r];
        for (i64 i = 0, c = 0; every > 0 && i < count && c < curve_rows; i += every, c++) {
            double sum = 0.0; /* np.linalg.norm over a row: the squares summed in order */
            for (int j = 0; j < N; j++) {
                double e = states[i * S_DIM + j] - desired[i * N + j];
                sum += e * e;
            }
            curves[(r * curve_rows + c) * 2] = times[i];
            curves[(r * curve_rows + c) * 2 + 1] = sqrt(sum);
        }
        rows[r * R_WIDTH + R_WALL_TIME_S] = (double)(ended.tv_sec - started.tv_sec) +
                                            1e-9 * (double)(ended.tv_nsec - started.tv_nsec);
    }
    return runs;
}
