/* What a mirror of cablesim_loop.h must agree on, as tables by name: the codes, limits and
 * thresholds, and the layout of every struct. cablesim/native/structs.py reads both when it
 * loads the library and refuses to run on any difference, so a constant changed on one
 * side only, or a field added, moved or retyped to another size, cannot go unnoticed.
 */
#include <stddef.h>

#include "internal.h"

#define CONSTANT(name) {#name, (double)(name)}

static const struct {
    const char *name;
    double value;
} CONSTANTS[] = {
    CONSTANT(CS_MAX_CABLES), CONSTANT(CS_MAX_PARAMS), CONSTANT(CS_MAX_PENDING), CONSTANT(CS_BARYCENTRE_MAX_CABLES), CONSTANT(CS_MPC_MAX_HORIZON),
    CONSTANT(CS_MPC_MAX_VARIABLES),
    CONSTANT(CS_EULER_SINGULARITY_COS), CONSTANT(CS_DIVERGED_POSITION_ERROR_M), CONSTANT(CS_WRENCH_RTOL),
    CONSTANT(CS_EXACT_CONDITION_LIMIT), CONSTANT(CS_STATIONARY_STEP_RTOL),
    CONSTANT(CS_REDUCED_COST_RTOL),
    CONSTANT(CS_INVERSE_DYNAMICS), CONSTANT(CS_ADAPTIVE), CONSTANT(CS_SLOTINE_LI), CONSTANT(CS_PID),
    CONSTANT(CS_MPC),
    CONSTANT(CS_MODIFICATION_NONE), CONSTANT(CS_MODIFICATION_SIGMA), CONSTANT(CS_MODIFICATION_E),
    CONSTANT(CS_SATURATION_FREEZE), CONSTANT(CS_SATURATION_DEFICIT),
    CONSTANT(CS_EXACT), CONSTANT(CS_CLOSED_FORM), CONSTANT(CS_QP), CONSTANT(CS_MIN_2_NORM),
    CONSTANT(CS_MIN_1_NORM), CONSTANT(CS_MIN_INF_NORM), CONSTANT(CS_PUNCTURE), CONSTANT(CS_BARYCENTRE),
    CONSTANT(CS_SENSOR_IDEAL), CONSTANT(CS_SENSOR_POSE), CONSTANT(CS_SENSOR_ENCODERS),
    CONSTANT(CS_ESTIMATOR_OBSERVER), CONSTANT(CS_ESTIMATOR_PLANT),
    CONSTANT(CS_EVENT_PAYLOAD), CONSTANT(CS_EVENT_WRENCH), CONSTANT(CS_EVENT_CABLE_BREAK),
    CONSTANT(CS_CONTROL_TENSION), CONSTANT(CS_CONTROL_LENGTH),
    CONSTANT(CS_OK), CONSTANT(CS_NOT_FINITE), CONSTANT(CS_TOO_FAR), CONSTANT(CS_GIMBAL_LOCK),
    CONSTANT(CS_STRUCTURE_SINGULAR), CONSTANT(CS_ESTIMATE_SINGULAR), CONSTANT(CS_MEASUREMENT_FAILED),
    CONSTANT(CS_LEFT_FRAME), CONSTANT(CS_CABLE_LENGTH), CONSTANT(CS_ORIENTATION_DIVERGED),
    CONSTANT(CS_CATENARY_SPAN_RTOL), CONSTANT(CS_CATENARY_MAX_ITERATIONS),
    CONSTANT(CS_EQUILIBRIUM_WRENCH_RTOL),
    CONSTANT(CS_EQUILIBRIUM_MAX_ITERATIONS),
    CONSTANT(CS_STATICS_OK), CONSTANT(CS_STATICS_BAD_INPUT), CONSTANT(CS_STATICS_FOLDED),
    CONSTANT(CS_STATICS_UNSOLVED), CONSTANT(CS_STATICS_NO_EQUILIBRIUM),
};

#define SIZE(type) {#type, sizeof(type)}
#define FIELD(type, field) {#type "." #field, offsetof(type, field)}

static const struct {
    const char *name;
    size_t value;
} LAYOUT[] = {
    SIZE(cs_robot), FIELD(cs_robot, n), FIELD(cs_robot, platform_anchors), FIELD(cs_robot, base_anchors),
    FIELD(cs_robot, pulleys), FIELD(cs_robot, tension_min), FIELD(cs_robot, tension_max),
    FIELD(cs_robot, gravity), FIELD(cs_robot, method), FIELD(cs_robot, bound_tol),

    SIZE(cs_law), FIELD(cs_law, kind), FIELD(cs_law, n_params), FIELD(cs_law, kp), FIELD(cs_law, kd),
    FIELD(cs_law, bt_p), FIELD(cs_law, gamma_inv), FIELD(cs_law, lambda), FIELD(cs_law, slotine_kd),
    FIELD(cs_law, min_mass), FIELD(cs_law, min_inertia_eigenvalue), FIELD(cs_law, modification),
    FIELD(cs_law, leakage), FIELD(cs_law, dead_zone), FIELD(cs_law, saturation), FIELD(cs_law, reference),
    FIELD(cs_law, composite), FIELD(cs_law, filter_bandwidth), FIELD(cs_law, prediction_gain),
    FIELD(cs_law, observer_bandwidth),
    FIELD(cs_law, pid_kp), FIELD(cs_law, pid_ki), FIELD(cs_law, pid_kd), FIELD(cs_law, pid_integral_limit),
    FIELD(cs_law, mpc_horizon), FIELD(cs_law, mpc_weights), FIELD(cs_law, mpc_null_space_weight),

    SIZE(cs_filter), FIELD(cs_filter, regressor), FIELD(cs_filter, wrench), FIELD(cs_filter, momentum),
    FIELD(cs_filter, remainder), FIELD(cs_filter, tensions), FIELD(cs_filter, applied),
    FIELD(cs_filter, samples),

    SIZE(cs_plant), FIELD(cs_plant, robot), FIELD(cs_plant, n_params), FIELD(cs_plant, params),
    FIELD(cs_plant, saturation_min), FIELD(cs_plant, saturation_max), FIELD(cs_plant, time_constant),
    FIELD(cs_plant, rate_limit), FIELD(cs_plant, winches),

    SIZE(cs_winches), FIELD(cs_winches, control), FIELD(cs_winches, axial_stiffness),
    FIELD(cs_winches, damping), FIELD(cs_winches, compensation), FIELD(cs_winches, radius),
    FIELD(cs_winches, inertia), FIELD(cs_winches, friction), FIELD(cs_winches, bandwidth),
    FIELD(cs_winches, torque_max), FIELD(cs_winches, weight_per_metre),
    FIELD(cs_winches, compensation_weight),

    SIZE(cs_sensors), FIELD(cs_sensors, kind), FIELD(cs_sensors, period_steps),
    FIELD(cs_sensors, latency_steps), FIELD(cs_sensors, estimator), FIELD(cs_sensors, pose_noise_std),
    FIELD(cs_sensors, resolution), FIELD(cs_sensors, length_noise_std), FIELD(cs_sensors, length_offsets),
    FIELD(cs_sensors, bandwidth),

    SIZE(cs_event), FIELD(cs_event, kind), FIELD(cs_event, step), FIELD(cs_event, end_step),
    FIELD(cs_event, cable), FIELD(cs_event, detected_step), FIELD(cs_event, params), FIELD(cs_event, wrench),
    FIELD(cs_event, frequency), FIELD(cs_event, phase), FIELD(cs_event, time),

    SIZE(cs_limits), FIELD(cs_limits, frame), FIELD(cs_limits, length_min), FIELD(cs_limits, length_max),
    FIELD(cs_limits, max_orientation_error), FIELD(cs_limits, keep_going),

    SIZE(cs_setup), FIELD(cs_setup, plant), FIELD(cs_setup, model), FIELD(cs_setup, law),
    FIELD(cs_setup, sensors), FIELD(cs_setup, events), FIELD(cs_setup, n_events),
    FIELD(cs_setup, control_period_steps), FIELD(cs_setup, steps), FIELD(cs_setup, dt), FIELD(cs_setup, seed),
    FIELD(cs_setup, q0), FIELD(cs_setup, qd0), FIELD(cs_setup, estimate0), FIELD(cs_setup, limits),

    SIZE(cs_record), FIELD(cs_record, q), FIELD(cs_record, qd), FIELD(cs_record, q_measured),
    FIELD(cs_record, tensions), FIELD(cs_record, applied), FIELD(cs_record, estimate),
    FIELD(cs_record, clamped), FIELD(cs_record, feasible), FIELD(cs_record, disturbance),
    FIELD(cs_record, wound), FIELD(cs_record, wound_rate),

    SIZE(cs_summary), FIELD(cs_summary, samples), FIELD(cs_summary, sum_position_sq),
    FIELD(cs_summary, max_position), FIELD(cs_summary, final_position), FIELD(cs_summary, sum_orientation_sq),
    FIELD(cs_summary, final_orientation), FIELD(cs_summary, min_tension), FIELD(cs_summary, max_tension),
    FIELD(cs_summary, clamped_steps), FIELD(cs_summary, infeasible_steps), FIELD(cs_summary, frozen_steps),
    FIELD(cs_summary, final_estimate), FIELD(cs_summary, stop_code), FIELD(cs_summary, stop_step),
    FIELD(cs_summary, stop_index), FIELD(cs_summary, stop_value), FIELD(cs_summary, violations),
    FIELD(cs_summary, qp_fallbacks),

    SIZE(cs_cable_end), FIELD(cs_cable_end, force), FIELD(cs_cable_end, direction),
    FIELD(cs_cable_end, direction_base), FIELD(cs_cable_end, tension_platform),
    FIELD(cs_cable_end, tension_base), FIELD(cs_cable_end, stiffness), FIELD(cs_cable_end, axial),
    FIELD(cs_cable_end, horizontal), FIELD(cs_cable_end, vertical), FIELD(cs_cable_end, flexibility),
    FIELD(cs_cable_end, iterations),

    SIZE(cs_statics), FIELD(cs_statics, robot), FIELD(cs_statics, axial_stiffness),
    FIELD(cs_statics, weight_per_metre), FIELD(cs_statics, mass), FIELD(cs_statics, centre),

    SIZE(cs_mpc), FIELD(cs_mpc, hessian), FIELD(cs_mpc, work), FIELD(cs_mpc, gradient), FIELD(cs_mpc, lower),
    FIELD(cs_mpc, upper), FIELD(cs_mpc, plan), FIELD(cs_mpc, multipliers), FIELD(cs_mpc, active),
    FIELD(cs_mpc, planned), FIELD(cs_mpc, iterations), FIELD(cs_mpc, fallbacks),
};

size_t cs_constants(const char **names, double *values, size_t capacity)
{
    const size_t count = sizeof CONSTANTS / sizeof *CONSTANTS;
    for (size_t i = 0; i < count && i < capacity; ++i) {
        names[i] = CONSTANTS[i].name;
        values[i] = CONSTANTS[i].value;
    }
    return count;
}

size_t cs_layout(const char **names, size_t *values, size_t capacity)
{
    const size_t count = sizeof LAYOUT / sizeof *LAYOUT;
    for (size_t i = 0; i < count && i < capacity; ++i) {
        names[i] = LAYOUT[i].name;
        values[i] = LAYOUT[i].value;
    }
    return count;
}
