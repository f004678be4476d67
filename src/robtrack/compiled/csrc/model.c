/* The model interface over the variant's model: the MODEL_* roles are the model's functions
 * as robtrack.compiled.c_translate renders them from the generated dispatch's tables (a model's own
 * coriolis_subtract and regressor_projection, or the dispatch's fallbacks over its inertia,
 * coriolis and regressor), and robtrack.compiled.dynamics.full_regressor. */

/* w[rhs] −= C(q, q̇) q̇ (C may be left at w[cor]) */
RT_INLINE void rt_coriolis_subtract(double *restrict w, i64 q, i64 dq, i64 theta, i64 cor,
                                    i64 rhs, i64 aux) {
    MODEL_CORIOLIS_SUBTRACT(w, q, dq, theta, cor, rhs, aux);
}

/* W = [Y, f] (n × p) at w[out] */
RT_INLINE void rt_full_regressor(double *restrict w, i64 q, i64 dq, i64 ddq, i64 out, i64 aux) {
    MODEL_REGRESSOR(w, q, dq, ddq, out, P_REG, aux);
    rt_friction_regressor(w, dq, out);
}

/* g = Wᵀ y and u = W g for W = W(q, q̇, q̈) (formed at w[W] unless the model has its own) */
RT_INLINE void rt_regressor_projection(double *restrict w, i64 q, i64 dq, i64 ddq, i64 y, i64 g,
                                       i64 u, i64 W, i64 aux) {
    MODEL_REGRESSOR_PROJECTION(w, q, dq, ddq, y, g, u, W, aux);
}
