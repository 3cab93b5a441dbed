/* The closed loop of cablesim in C: control laws, tension distribution, plant, sensors,
 * actuators, events and the RK4 loop, written once. cablesim's Python controllers and
 * simulator call these functions through ctypes (cablesim/native/compiled.py builds this folder
 * together with generated/c into one library); examples/c compiles the same sources.
 *
 * Conventions are those of cablesim (docs/model.md): q = [x, y, z, θ1, θ2, θ3],
 * ρ = [m, Ixx, Iyy, Izz, Ixy, Ixz, Iyz] about the centre of mass (7 parameters) or
 * ρ₁₀ = [m, m·cx, m·cy, m·cz, Ixx, …, Iyz] about a reference point O (10, the *_rho10
 * kernels), K(q) u = M q̈ + c + g, row-major arrays, cable
 * arrays (n, 3). A desired motion is 18 numbers [q_d, q̇_d, q̈_d]. Every struct holds only
 * 8-byte fields (doubles, int64_t, pointers), so its layout has no padding; the Python
 * mirror (cablesim/native/structs.py) checks every field's offset against cs_layout() and
 * its own constants against cs_constants() when it loads the library.
 * Nothing here allocates except cs_run_new; nothing keeps global state.
 */
#ifndef CABLESIM_LOOP_H
#define CABLESIM_LOOP_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define CS_MAX_CABLES 64
#define CS_MAX_PARAMS 10   /* ρ has 7 or 10 entries */
#define CS_MAX_PENDING 4096 /* samples on their way from sensor to controller */
#define CS_BARYCENTRE_MAX_CABLES 8 /* CS_BARYCENTRE: a null space of at most 2 dimensions */
#define CS_MPC_MAX_HORIZON 50      /* CS_MPC: control periods in its horizon */
#define CS_MPC_MAX_VARIABLES 160   /* CS_MPC: its QP's tensions n · horizon (cs_boxqp's largest) */

/* Thresholds of the loop, each defined once on the Python side too (cablesim.checks). */
#define CS_EULER_SINGULARITY_COS 1e-6    /* |cos θ2| below this: P(Θ) is singular (gimbal lock) */
#define CS_DIVERGED_POSITION_ERROR_M 10.0 /* a position error this large is no longer tracking */
#define CS_WRENCH_RTOL 1e-9              /* a wrench is met within this normwise backward error */
#define CS_EXACT_CONDITION_LIMIT 1e10    /* K is singular above this 1-norm condition number */
#define CS_STATIONARY_STEP_RTOL 1e-12    /* forward kinematics is stationary below this step × (1 + |q|) */
#define CS_REDUCED_COST_RTOL 1e-9        /* min-1/inf-norm: a reduced cost this small (relative) is zero */

/* Laws, tension methods, sensors, estimators, events: the codes cablesim uses. */
enum { CS_INVERSE_DYNAMICS = 0, CS_ADAPTIVE = 1, CS_SLOTINE_LI = 2, CS_PID = 3, CS_MPC = 4 };
/* The adaptive laws' robust modifications (docs/model.md): the leakage, and what a command
 * the cables did not realise does to the adaptation. Zero is today's law. */
enum { CS_MODIFICATION_NONE = 0, CS_MODIFICATION_SIGMA = 1, CS_MODIFICATION_E = 2 };
enum { CS_SATURATION_FREEZE = 0, CS_SATURATION_DEFICIT = 1 };
enum { CS_EXACT = 0, CS_CLOSED_FORM = 1, CS_QP = 2, CS_MIN_2_NORM = 3, CS_MIN_1_NORM = 4,
       CS_MIN_INF_NORM = 5, CS_PUNCTURE = 6, CS_BARYCENTRE = 7 };
enum { CS_SENSOR_IDEAL = 0, CS_SENSOR_POSE = 1, CS_SENSOR_ENCODERS = 2 };
enum { CS_ESTIMATOR_OBSERVER = 0, CS_ESTIMATOR_PLANT = 1 };
enum { CS_EVENT_PAYLOAD = 0, CS_EVENT_WRENCH = 1, CS_EVENT_CABLE_BREAK = 2 };
/* What a winch controls (docs/cables.md): the tension it pulls with, or the length it winds. */
enum { CS_CONTROL_TENSION = 0, CS_CONTROL_LENGTH = 1 };
/* Why a run stops: the codes of cablesim/failures.py. */
enum {
    CS_OK = 0, CS_NOT_FINITE = 1, CS_TOO_FAR = 2, CS_GIMBAL_LOCK = 3, CS_STRUCTURE_SINGULAR = 4,
    CS_ESTIMATE_SINGULAR = 5, CS_MEASUREMENT_FAILED = 6,
    /* The run's limits (cs_limits): the run stops there unless it keeps going. */
    CS_LEFT_FRAME = 7, CS_CABLE_LENGTH = 8, CS_ORIENTATION_DIVERGED = 9
};

/* A robot as a controller or a plant knows it. */
typedef struct {
    int64_t n;                       /* cables, 6 ≤ n ≤ CS_MAX_CABLES */
    const double *platform_anchors;  /* (n, 3) a_i, body frame, relative to the centre of mass */
    const double *base_anchors;      /* (n, 3) b_i, world frame */
    const double *pulleys;           /* (n, 4) [swivel axis, radius] of a pulley at each b_i
                                      * (radius 0: a point anchor); NULL: point anchors only */
    const double *tension_min;       /* (n,) the limits the distribution aims within */
    const double *tension_max;       /* (n,) */
    double gravity;                  /* m/s² along −z */
    int64_t method;                  /* CS_EXACT (n = 6), CS_CLOSED_FORM, CS_QP, CS_MIN_2_NORM,
                                      * CS_MIN_1_NORM, CS_MIN_INF_NORM, CS_PUNCTURE, CS_BARYCENTRE
                                      * (n ≤ CS_BARYCENTRE_MAX_CABLES) */
    double bound_tol;                /* tensions within the limits up to this (N) */
} cs_robot;

/* A control law and its gains (diagonals). */
typedef struct {
    int64_t kind;                    /* CS_INVERSE_DYNAMICS, CS_ADAPTIVE, CS_SLOTINE_LI, CS_PID, CS_MPC */
    int64_t n_params;                /* of ρ̂: 7 (about the centre of mass) or 10 (about O) */
    double kp[6], kd[6];             /* v = q̈_d − K_D q̃̇ − K_P q̃ */
    double bt_p[6 * 12];             /* Bᵀ P_L of the paper's law, B = [0; I] */
    double gamma_inv[CS_MAX_PARAMS]; /* adaptation rates Γ⁻¹, n_params of them */
    double lambda[6], slotine_kd[6]; /* Slotine-Li: s = q̃̇ + Λ q̃, K u = Y ρ̂ − K_D s */
    double min_mass, min_inertia_eigenvalue;  /* the projection's admissible set */
    /* Robust modifications of both adaptive laws, all off when zero (docs/model.md). With
     * W, ε the law's regressor and error (the paper's law: Φ, Bᵀ P_L ξ; Slotine-Li: Y, s):
     *   ρ̂̇ = −Γ⁻¹ (Wᵀ ε + ℓ (ρ̂ − ρ₀)),  ℓ = σ (CS_MODIFICATION_SIGMA), ν |ε| (CS_MODIFICATION_E), 0;
     * ρ̂̇ = 0 while |ε| ≤ dead_zone; CS_SATURATION_DEFICIT adapts from a command the cables
     * did not realise with the error its wrench deficit holds removed from ε. */
    int64_t modification;            /* CS_MODIFICATION_NONE, _SIGMA, _E */
    double leakage;                  /* σ or ν */
    double dead_zone;                /* |ε| at or below this: no adaptation; 0: none */
    int64_t saturation;              /* CS_SATURATION_FREEZE (not adapted) or CS_SATURATION_DEFICIT */
    double reference[CS_MAX_PARAMS]; /* ρ₀, where the leakage pulls: the estimate the controller started from */
    /* Composite adaptation of Slotine-Li (Slotine and Li 1989), off when zero: the tracking
     * term plus the prediction error of the filtered model (cs_filter, docs/model.md),
     *   ρ̂̇ = −Γ⁻¹ (Yᵀ s + Wᵀ R (W ρ̂ − τ_f)),  R = prediction_gain · K_D⁻¹,
     * the dead zone acting on the tracking term only, the leakage as above. */
    int64_t composite;               /* 1: on (CS_SLOTINE_LI only) */
    double filter_bandwidth;         /* rad/s, λ_f of the first-order filter λ_f / (s + λ_f) */
    double prediction_gain;          /* dimensionless weight of the prediction error, > 0 when on */
    /* The disturbance observer (cs_disturbance_sample, docs/model.md), off when zero: any law
     * asks the cables for its wrench less the estimate d̂ of what acts beyond them and ρ̂. */
    double observer_bandwidth;       /* rad/s, λ_O of d̂'s first-order response; 0: off */
    /* The cable-space PID (CS_PID, on winches that wind length only, docs/cables.md): on each
     * cable's length error e = l̂(q_d) − l̂(q) (the controller's robot at the desired and the
     * measured pose) it commands the wound length
     *   L0_c = l̂(q_d) EA_c/(EA_c + u) + k_P e + k_I clip(∫e, ±I_max) + k_D ė,
     *   L̇0_c = l̂̇(q_d) EA_c/(EA_c + u) + k_P ė + k_I d/dt ∫e      (no k_D ë: it needs q̈),
     * u the model's tensions of the desired motion (Y(q_d, q̇_d, q̈_d) ρ̂ distributed at q_d),
     * also the motors' feed-forward; ∫e stops growing beyond ±I_max (anti-windup). Sampled
     * (control_period_steps > 0) the lengths of a sample are held over its period. */
    double pid_kp[CS_MAX_CABLES];    /* m of wound length per m of error (dimensionless) */
    double pid_ki[CS_MAX_CABLES];    /* 1/s */
    double pid_kd[CS_MAX_CABLES];    /* s */
    double pid_integral_limit[CS_MAX_CABLES]; /* I_max, m·s, > 0 */
    /* Model predictive control (CS_MPC, sampled only; cs_mpc_command, docs/model.md): a QP
     * over mpc_horizon control periods in the tensions u_0..u_{N−1} within the limits,
     *   min Σ_k ‖r_k‖²_W + ν Σ_k ‖N_k (u_k − t_k)‖²,  r_k = z_k + K_D ė_k + K_P e_k,
     * z_k = M̂_k⁻¹ (K_k u_k − ĥ_k) − q̈_d,k the predicted error acceleration, e_k, ė_k its
     * integral over the horizon, N_k the null space projector of K_k, t_k the distribution's
     * target: the inverse-dynamics command whenever no bound is active. */
    int64_t mpc_horizon;             /* N, 1 ≤ N ≤ CS_MPC_MAX_HORIZON, n · N ≤ CS_MPC_MAX_VARIABLES */
    double mpc_weights[6];           /* W's diagonal, on the residual's (m/s²)² and (rad/s²)² */
    double mpc_null_space_weight;    /* ν, (m/s²)² per N², > 0 */
} cs_law;

/* Winches that wind length (control CS_CONTROL_LENGTH) on elastic or catenary cables; every
 * field is unused under CS_CONTROL_TENSION. Each winch i is a drum of radius r, inertia J (motor
 * and drum, at the drum) and viscous friction b (its own: every drum field is one per cable),
 * so that along the cable it is a mass
 * m = J/r² with friction b/r² on the wound (unstretched) length L0:
 *   m L̈0 = t − F − (b/r²) L̇0,   F = τ/r,  τ = clip(r (u − m (ω² (L0_c − L0) + 2ω (L̇0_c − L̇0))), ±torque_max)
 * with the cable's tension t = EA (l − L0)/L0 + c (l̇ − L̇0)/L0 while stretched (l > L0;
 * clipped at 0: a cable cannot push), 0 while slack; u the law's tension (saturated into
 * the winch's range) as the motor's feed-forward, ω = 2π·bandwidth (a critically damped
 * loop on m), and the commanded length L0_c = l̂ EA_c/(EA_c + u), L̇0_c = l̂̇ EA_c/(EA_c + u)
 * from the cable lengths l̂ of the controller's robot at the measured pose, EA_c the
 * controller's model of the cable (compensation), or L0_c = l̂ (compensation NULL). */
typedef struct {
    int64_t control;                 /* CS_CONTROL_TENSION (the other fields unused) or CS_CONTROL_LENGTH */
    const double *axial_stiffness;   /* (n,) EA of the plant's cables, N */
    const double *damping;           /* (n,) c of the plant's cables, N·s */
    const double *compensation;      /* (n,) EA_c of the controller's model, N; NULL: none */
    const double *radius;            /* (n,) m, > 0 */
    const double *inertia;           /* (n,) kg·m², > 0 */
    const double *friction;          /* (n,) N·m·s/rad */
    const double *bandwidth;         /* (n,) Hz, of the position loop */
    const double *torque_max;        /* (n,) N·m */
    /* Catenaries (docs/cables.md), NULL: every cable elastic. A plant's cable of w > 0 pulls
     * the platform with its platform-end force along its tangent and the drum with its base-end
     * tension (cs_sagging_cables); with compensation, a cable whose model has w_c > 0 is wound
     * for the law's tension at the platform end on the model's catenary (cs_wound_length: L0_c,
     * L̇0_c at the measured pose), and its motor's feed-forward is that catenary's base tension. */
    const double *weight_per_metre;  /* (n,) w of the plant's cables, N/m; NULL: none sag */
    const double *compensation_weight; /* (n,) w_c of the controller's model, N/m; NULL: none */
} cs_winches;

/* The filters of composite adaptation, advanced once per control period by cs_filter_sample
 * (both start at zero, so that W ρ = τ_f holds from the first sample for the true ρ):
 *   τ_f = F[K u],  W = F[d/dt Y_p] + F[Y_r],  F = λ_f / (s + λ_f),
 * Y_p ρ = M q̇ the momentum and Y_r ρ = g − Cᵀ q̇ (generated kernels): Y(q, q̇, q̈) without q̈. */
typedef struct {
    double regressor[6 * CS_MAX_PARAMS]; /* W, 6 × n_params */
    double wrench[6];                    /* τ_f, N and N·m */
    double momentum[6 * CS_MAX_PARAMS];  /* Y_p at the last sample */
    double remainder[6 * CS_MAX_PARAMS]; /* Y_r at the last sample */
    double tensions[CS_MAX_CABLES];      /* clip(u) of the command held from the last sample */
    double applied[6];                   /* K(q) clip(u) of it at the last sample */
    int64_t samples;                     /* taken so far */
} cs_filter;

/* The true robot with its actuators. */
typedef struct {
    cs_robot robot;                  /* geometry and gravity (its method is unused) */
    int64_t n_params;                /* 7 or 10 */
    const double *params;            /* (n_params,) the platform at t = 0 */
    const double *saturation_min;    /* (n,) the winches' tension range */
    const double *saturation_max;    /* (n,) */
    double time_constant;            /* s, first-order lag of each winch; 0: none */
    double rate_limit;               /* N/s, |u̇| of each winch; inf: none (needs a lag) */
    cs_winches winches;              /* length control (no lag then); zero: tension sources */
} cs_plant;

/* What the controller measures. */
typedef struct {
    int64_t kind;                    /* CS_SENSOR_IDEAL, CS_SENSOR_POSE, CS_SENSOR_ENCODERS */
    int64_t period_steps;            /* a sample every this many steps (pose, encoders) */
    int64_t latency_steps;           /* a sample reaches the controller this many steps later */
    int64_t estimator;               /* CS_ESTIMATOR_OBSERVER or CS_ESTIMATOR_PLANT */
    double pose_noise_std[6];        /* m, rad: Gaussian, per coordinate */
    double resolution;               /* m per encoder count; 0: none */
    double length_noise_std;         /* m */
    const double *length_offsets;    /* (n,) m: each encoder's zero error */
    double bandwidth;                /* Hz, the observer's triple pole at −2π·bandwidth */
} cs_sensors;

/* Something that happens to the plant during a run, at the start of a step. */
typedef struct {
    int64_t kind;                    /* CS_EVENT_PAYLOAD, CS_EVENT_WRENCH, CS_EVENT_CABLE_BREAK */
    int64_t step;                    /* the step at whose start it happens */
    int64_t end_step;                /* wrench: the step at whose start it stops */
    int64_t cable;                   /* cable break: which cable (from 0) */
    int64_t detected_step;           /* cable break: from this step on the controller knows */
    double params[CS_MAX_PARAMS];    /* payload: Δρ (the plant's model) added to the platform */
    double wrench[6];                /* wrench: world-frame force at C (N), world-frame moment (N·m) */
    double frequency;                /* wrench: rad/s; 0 for a step */
    double phase;                    /* wrench: rad; w(t) = wrench · sin(frequency (t − time) + phase) */
    double time;                     /* s, the step's start time */
} cs_event;

/* Where a run must stay: the platform's reference point inside a box (the robot's frame,
 * down to the floor), each cable's length within its range, the orientation error below a
 * bound. Checked at every sample; the first sample outside stops the run with its code
 * (cs_summary.stop_*) unless keep_going, which only records it. All zero: nothing checked. */
typedef struct {
    const double *frame;             /* (6,) [x0, y0, z0, x1, y1, z1] m; NULL: not checked */
    const double *length_min;        /* (n,) m; NULL: lengths not checked */
    const double *length_max;        /* (n,) m */
    double max_orientation_error;    /* rad, of |Θ − Θ_d|; 0 or inf: not checked */
    int64_t keep_going;              /* 1: record the first violation and go on */
} cs_limits;

/* Everything a run needs; the arrays it points to must outlive the run. */
typedef struct {
    cs_plant plant;
    cs_robot model;                  /* the controller's robot */
    cs_law law;
    cs_sensors sensors;
    const cs_event *events;          /* sorted by step */
    int64_t n_events;
    int64_t control_period_steps;    /* 0: control at every RK stage, ρ̂ integrated by RK4
                                      * (not for a composite law) */
    int64_t steps;                   /* RK4 steps of the run */
    double dt;                       /* s */
    uint64_t seed;                   /* of the sensor noise */
    const double *q0, *qd0;          /* (6,) the initial state */
    const double *estimate0;         /* (law.n_params,) ρ̂ at t = 0, admissible */
    cs_limits limits;
} cs_setup;

/* Where cs_run_steps writes sample k (t_k = k dt) of a run; a NULL array is not recorded. */
typedef struct {
    double *q, *qd;                  /* (K+1, 6) the true state */
    double *q_measured;              /* (K+1, 6) the pose the controller used at t_k */
    double *tensions;                /* (K+1, n) commanded */
    double *applied;                 /* (K+1, n) what the winches pulled with */
    double *estimate;                /* (K+1, law.n_params) ρ̂ */
    uint8_t *clamped;                /* (K+1,) in the step from t_k a command reached a winch's limit */
    uint8_t *feasible;               /* (K+1,) the command at t_k met its wrench within the limits */
    double *disturbance;             /* (K+1, 6) the observer's d̂ that the command at t_k subtracted */
    double *wound, *wound_rate;      /* (K+1, n) winches that wind length: the drums' L0 (m) and L̇0
                                      * (m/s) at t_k; not written under tension sources */
} cs_record;

/* Running statistics over the samples k = 0..K, kept whatever is recorded. */
typedef struct {
    int64_t samples;
    double sum_position_sq, max_position, final_position;   /* |c − c_d|, m */
    double sum_orientation_sq, final_orientation;           /* |Θ − Θ_d|, rad */
    double min_tension, max_tension;                        /* commanded, N */
    int64_t clamped_steps;                                  /* a command at or beyond a limit */
    int64_t infeasible_steps;                               /* the command missed its wrench */
    int64_t frozen_steps;                                   /* ρ̂ not adapted: command not realised */
    double final_estimate[CS_MAX_PARAMS];
    /* The first sample outside the run's limits (cs_limits): its code (CS_OK: none), the
     * sample k, which coordinate (frame: 0-2 below x0, y0, z0, 3-5 above x1, y1, z1) or
     * cable, and the value that left (m, or rad); violations counts such samples. */
    int64_t stop_code, stop_step, stop_index;
    double stop_value;
    int64_t violations;
    int64_t qp_fallbacks;                                   /* CS_MPC: periods whose QP failed */
} cs_summary;

typedef struct cs_run cs_run;

/* The library's contract with a mirror of this header, as tables by name: cs_constants the
 * codes, limits and thresholds above ("CS_MAX_CABLES", ...), cs_layout the size of each
 * struct ("cs_robot") and the byte offset of each of its fields ("cs_robot.gravity").
 * Each writes its first `capacity` entries (names and values may be NULL when capacity is
 * 0) and returns how many it has. */
size_t cs_constants(const char **names, double *values, size_t capacity);
size_t cs_layout(const char **names, size_t *values, size_t capacity);

/* ------------------------------------------------------------------ control laws */
/* The generalised wrench the law asks for at the measured state, with ρ̂ of law->n_params
 * entries (7 or 10, the model of the generated kernels it uses). Returns CS_OK or
 * CS_NOT_FINITE. */
int cs_wrench(const cs_law *law, const cs_robot *model, const double q[6], const double qd[6],
              const double desired[18], const double *estimate, double wrench[6]);

/* The law's tensions: wrench, then distribution by model->method over the cables not
 * known to be broken (known_broken may be NULL). Returns CS_OK, CS_NOT_FINITE or
 * CS_STRUCTURE_SINGULAR; *feasible says whether they meet the wrench within the limits. */
int cs_command(const cs_law *law, const cs_robot *model, const double q[6], const double qd[6],
               const double desired[18], const double *estimate, const uint8_t *known_broken,
               double *tensions, double wrench[6], int64_t *feasible);

/* ρ̂̇ (law->n_params entries) at the measured state and acceleration (zero for inverse
 * dynamics); a composite law adds the prediction error of `filter` (NULL: none yet).
 * Returns CS_OK or CS_ESTIMATE_SINGULAR. */
int cs_estimate_rate(const cs_law *law, const cs_robot *model, const double q[6], const double qd[6],
                     const double qdd[6], const double desired[18], const double *estimate,
                     const cs_filter *filter, double *rate);

/* ρ̂̇ as cs_estimate_rate, for a command `tensions` (the model's cables) that the cables did
 * not realise: CS_SATURATION_DEFICIT removes from ε the error that the wrench deficit
 * Δw = w − K clip(tensions) holds at steady state (docs/model.md); CS_SATURATION_FREEZE
 * gives zero. A law with a disturbance observer adapts on every command so (the loop calls
 * this for realised ones too, where Δw = d̂, its compensation). Returns as
 * cs_estimate_rate, or CS_NOT_FINITE for a cable of zero length. */
int cs_estimate_rate_unrealised(const cs_law *law, const cs_robot *model, const double q[6], const double qd[6],
                                const double qdd[6], const double desired[18], const double *estimate,
                                const double *tensions, const cs_filter *filter, double *rate);

/* The nearest admissible ρ̂ (law->n_params entries), overwritten. 7 parameters: m̂ ≥ min_mass and
 * eig(Î) ≥ min_inertia_eigenvalue (nearest in the Frobenius norm of Î). 10 parameters: the
 * pseudo-inertia matrix J = [[Σ, h], [hᵀ, m]], its last row and column scaled by
 * L = √(min_inertia_eigenvalue / min_mass), has eigenvalues ≥ min_inertia_eigenvalue
 * (nearest in the Frobenius norm of the scaled J); that implies m̂ ≥ min_mass and a
 * physically consistent platform (docs/model.md). */
void cs_project(const cs_law *law, double *estimate);

/* The sampled update ρ̂ ← Π(ρ̂ + dt ρ̂̇): what a controller running every dt does, in the
 * simulator and in a user's loop. Returns as cs_estimate_rate. */
int cs_update(const cs_law *law, const cs_robot *model, const double q[6], const double qd[6],
              const double qdd[6], const double desired[18], const cs_filter *filter, double *estimate,
              double dt);

/* The sampled update after a command `tensions` the cables did not realise: with
 * cs_estimate_rate_unrealised's ρ̂̇ (ρ̂ unchanged under CS_SATURATION_FREEZE without an
 * observer). */
int cs_update_unrealised(const cs_law *law, const cs_robot *model, const double q[6], const double qd[6],
                         const double qdd[6], const double desired[18], const double *tensions,
                         const cs_filter *filter, double *estimate, double dt);

/* Composite adaptation's filters (law->composite) at a control sample (q, q̇), `tensions`
 * (the model's cables) the command held from it for `period` s, the sample period: over
 * the period since the last sample, F advanced exactly for an input held there (factor
 * a = exp(−λ_f period)), that input the period's mean: the momentum's difference quotient
 * (the exact mean of d/dt Y_p), Y_r and K(q) clip(u) of the last command by the trapezoid;
 * that makes W ρ − τ_f second order in the period on a smooth motion. A law that is not composite leaves
 * the filter alone. Returns CS_OK, or CS_NOT_FINITE for a cable of zero length. */
int cs_filter_sample(const cs_law *law, const cs_robot *model, cs_filter *filter, const double q[6],
                     const double qd[6], const double *tensions, double period);

/* ------------------------------------------------------------ disturbance observer */
/* The momentum-based disturbance observer (law->observer_bandwidth = λ_O > 0; 0: these do
 * nothing and d̂ = 0). Its state is a cs_filter at λ_O (from zero), sampled with the
 * controller: cs_disturbance_sample advances it to the sample (q, q̇) over the `period` s
 * since the last for the command held there, as cs_filter_sample does, and gives
 *   d̂ = W ρ̂ − τ_f = F[ṗ + g − Cᵀ q̇ − K clip(u)],  F = λ_O / (s + λ_O),  p = M(q, ρ̂) q̇,
 * with the model's ρ̂ (estimate) applied to the filtered regressor: the external generalised
 * wrench plus the model's error, through a first-order lag of time constant 1/λ_O, without
 * q̈ (zero before two samples). cs_disturbance_hold then records the command `tensions` held
 * from (q). Both return CS_OK or CS_NOT_FINITE (a cable of zero length; d̂ not finite). */
int cs_disturbance_sample(const cs_law *law, const cs_robot *model, cs_filter *filter, const double q[6],
                          const double qd[6], const double *estimate, double period, double disturbance[6]);
int cs_disturbance_hold(const cs_law *law, const cs_robot *model, cs_filter *filter, const double q[6],
                        const double *tensions);

/* cs_command for the wrench w − d̂, the observer's compensation; `wrench` returns w − d̂, the
 * wrench distributed. disturbance NULL: cs_command. */
int cs_command_compensated(const cs_law *law, const cs_robot *model, const double q[6], const double qd[6],
                           const double desired[18], const double *estimate, const double *disturbance,
                           const uint8_t *known_broken, double *tensions, double wrench[6], int64_t *feasible);

/* The cable-space PID's commanded wound lengths L0_c and rates L̇0_c (n, cs_law's CS_PID) at
 * the measured state for the desired motion, the integrals ∫e (n) and the feed-forward
 * tensions (n, saturated); compensation (n) is EA_c, NULL: none (ratio 1). integral_rate
 * (n) receives d/dt ∫e: e, or 0 where ∫e is at ±I_max and e would take it further.
 * Returns CS_OK or CS_NOT_FINITE (a cable of zero length). */
int cs_pid_lengths(const cs_law *law, const cs_robot *model, const double q[6], const double qd[6],
                   const double desired[18], const double *integral, const double *compensation,
                   const double *tensions, double *target, double *target_rate, double *integral_rate);

/* ------------------------------------------------------------ model predictive control */
/* cs_boxqp: min ½ xᵀ H x + gᵀ x s.t. lo ≤ x ≤ hi (H dim × dim row-major, symmetric positive
 * definite, dim ≤ CS_MPC_MAX_VARIABLES; a bound may be infinite) by a primal active-set
 * method (boxqp.c). active (dim) is the working set, CS_FREE, CS_AT_LOWER or CS_AT_UPPER
 * (any other value: free): on entry a warm start, with x (dim) the start point (clipped
 * into the bounds); on exit the optimum's, x the optimum and multipliers (dim) μ = H x + g
 * on the bounds held (≥ 0 at lo, ≤ 0 at hi), 0 on the free variables. work holds
 * dim² + 2 dim doubles. Returns CS_BOXQP_SOLVED, or CS_BOXQP_FAILED: H_FF not positive
 * definite, lo > hi, dim out of range, or CS_BOXQP_MAX_ITERATIONS(dim) iterations spent
 * (x then feasible, not optimal). *iterations counts the working sets solved. */
enum { CS_FREE = 0, CS_AT_LOWER = -1, CS_AT_UPPER = 1 };
enum { CS_BOXQP_SOLVED = 0, CS_BOXQP_FAILED = 1 };
#define CS_BOXQP_MAX_DIM CS_MPC_MAX_VARIABLES
#define CS_BOXQP_MAX_ITERATIONS(dim) (10 * (dim) + 50)
#define CS_BOXQP_MULTIPLIER_RTOL 1e-12 /* of |g_i| + Σ_j |H_ij x_j|: a multiplier this small is zero */
int cs_boxqp(int64_t dim, const double *H, const double *g, const double *lo, const double *hi,
             int64_t *active, double *x, double *multipliers, double *work, int64_t *iterations);

/* What model predictive control keeps from one period to the next (the last plan, the warm
 * start of the next QP) and its workspace: a caller allocates it zeroed (calloc), one per
 * controller. */
typedef struct {
    double hessian[CS_MPC_MAX_VARIABLES * CS_MPC_MAX_VARIABLES];
    double work[CS_MPC_MAX_VARIABLES * (CS_MPC_MAX_VARIABLES + 2)];
    double gradient[CS_MPC_MAX_VARIABLES];
    double lower[CS_MPC_MAX_VARIABLES], upper[CS_MPC_MAX_VARIABLES];
    double plan[CS_MPC_MAX_VARIABLES];        /* u_0..u_{N−1} of the last solve */
    double multipliers[CS_MPC_MAX_VARIABLES]; /* its bounds' */
    int64_t active[CS_MPC_MAX_VARIABLES];     /* its working set */
    int64_t planned;                          /* 1: plan and active hold the last period's solve */
    int64_t iterations;                       /* of the last solve */
    int64_t fallbacks;                        /* periods whose QP failed */
} cs_mpc;

/* The tensions of model predictive control (law->kind CS_MPC, cs_law's mpc_*) at the
 * measured state: desired holds the desired motion [q_d, q̇_d, q̈_d] at t + j·period for
 * j = 0..N−1, row j at desired + j·stride. M̂, ĥ = c + g (ρ̂ = estimate) and K are taken at
 * the measured state for k = 0 and at the desired (q_d, q̇_d) for k ≥ 1, so that the QP is
 * one convex QP; bounds are the model's limits, [0, 0] for a cable known to be broken
 * (known_broken may be NULL), whose column of K is zero. t_k: the middle of the limits
 * (their lower one if unbounded), 0 under CS_MIN_2_NORM. `wrench` returns the
 * inverse-dynamics wrench w of the same gains, *feasible whether K u_0 meets it
 * (CS_WRENCH_RTOL): always when no bound is active in the plan; a bound ahead may trade
 * some of w for the periods after. If the QP fails (cs_boxqp)
 * the command is inverse dynamics' (cs_command) clipped into the limits, mpc->fallbacks
 * counts it and the next QP starts cold. Returns CS_OK, CS_NOT_FINITE (a horizon or size
 * out of range, a cable of zero length, a non-finite input), CS_ESTIMATE_SINGULAR (M̂
 * singular) or CS_STRUCTURE_SINGULAR (K Kᵀ singular). */
int cs_mpc_command(const cs_law *law, const cs_robot *model, const double q[6], const double qd[6],
                   const double *desired, int64_t stride, double period, const double *estimate,
                   const uint8_t *known_broken, cs_mpc *mpc, double *tensions, double wrench[6], int64_t *feasible);

/* ------------------------------------------------------------ tension distribution */
/* Tensions u (n) with K u = w within [lower, upper], exact, feasible and singular meaning
 * what the docstring of cablesim/tensions/distribute.py says: method CS_EXACT (n = 6, the
 * solve as it is, any sign), CS_CLOSED_FORM (Pott, clipped), CS_QP (min |u − u_mid|² by a
 * dual active-set method), CS_MIN_2_NORM (min uᵀ W u by the same method, W = diag(weights),
 * the identity when weights is NULL; the other methods ignore weights), CS_MIN_1_NORM (the
 * least Σ u) or CS_MIN_INF_NORM (the least max u), linear programs by a bounded-variable
 * simplex method made unique by the minimum 2-norm tensions on their optimal face,
 * CS_PUNCTURE (the minimum-norm tensions, or the point where the segment from them to the
 * closed form's enters the limits) or CS_BARYCENTRE (the centroid of the feasible tensions,
 * at most CS_BARYCENTRE_MAX_CABLES cables not fixed, all bounded: more cables, or an upper
 * limit of INFINITY, are reported infeasible; cablesim refuses a robot with either by name);
 * when a QP, a linear program or the barycentre is infeasible, the tensions within the
 * limits whose wrench is nearest to w. bound_tol is the tolerance on the limits
 * (cablesim.checks.bound_tolerance). Cables with fixed[i] != 0 carry no tension and are left
 * out (fixed may be NULL). Returns CS_OK, or CS_STRUCTURE_SINGULAR where K is singular for
 * the exact solve; *feasible as cablesim.tensions.distribute.TensionResult.feasible,
 * *iterations the method's solves, active-set steps, simplex pivots and the second stage's
 * active-set steps (the linear programs) or (CS_BARYCENTRE) the polytope's vertices. */
int cs_distribute(int64_t method, int64_t n, const double *K, const double w[6], const double *lower,
                  const double *upper, const double *weights, double bound_tol, const uint8_t *fixed,
                  double *u, int64_t *feasible, int64_t *iterations);

/* ------------------------------------------------------------------------- plant */
/* q̈ of the plant with platform ρ = params (plant->n_params) under the given tensions and an external
 * generalised force (may be NULL). Returns CS_OK or CS_NOT_FINITE. */
int cs_plant_acceleration(const cs_plant *plant, const double *params, const double q[6],
                          const double qd[6], const double *applied, const double *external,
                          double qdd[6]);

/* The tensions (n) of the plant's elastic cables at state q, q̇ with wound lengths L0 and
 * their rates L̇0 (cs_winches' law; broken may be NULL). Returns CS_OK or CS_NOT_FINITE
 * (a wound length not positive). */
int cs_elastic_tensions(const cs_plant *plant, const double q[6], const double qd[6], const double *wound,
                        const double *wound_rate, const uint8_t *broken, double *tensions);

/* The plant's catenaries (cs_winches' weight_per_metre; nothing without) at pose q on wound
 * lengths L0 (n): for each cable of w > 0, not broken, its tension at the platform τ_A
 * (tension_platform) and at the drum τ_B (tension_base), the others left as they are, and
 * `sag` (6) the generalised force of their tangents' departure from the chords, Σ Jᵢᵀ fᵢ − Kᵢ τ_Aᵢ,
 * to add to K(q) τ_A. Returns CS_OK or CS_NOT_FINITE (a catenary with no solution). */
int cs_sagging_cables(const cs_plant *plant, const double q[6], const double *wound, const uint8_t *broken,
                      double *tension_platform, double *tension_base, double sag[6]);

/* The drums' L̈0 (n) of cs_winches' law for the cables' tensions, the commands (L0_c, L̇0_c,
 * feed-forward u) and the drums' state. */
void cs_winch_acceleration(const cs_plant *plant, const double *tensions, const double *target,
                           const double *target_rate, const double *feedforward, const double *wound,
                           const double *wound_rate, double *acceleration);

/* One RK4 step of dt of the platform alone under tensions held constant (no actuator lag,
 * no events): the integrator of the simulator, for a loop written around it. */
int cs_plant_step(const cs_plant *plant, double q[6], double qd[6], const double *applied, double dt);

/* --------------------------------------------------------------------- sensors */
/* Gains (g, h, k) of the observer for a sample period (s) and bandwidth (Hz): see docs/loop.md. */
void cs_observer_gains(double period, double bandwidth, double gains[3]);

/* The pose whose cable lengths (model's geometry) are nearest to `lengths`, by Gauss-Newton
 * from q, with the contract of cablesim/model/kinematics.py (its docstring) and any residual
 * accepted: CS_OK with q the stationary pose, or CS_MEASUREMENT_FAILED with q the iterate of
 * the smallest residual reached. */
int cs_forward_kinematics(const cs_robot *model, const double *lengths, double q[6]);

/* count standard normal numbers from the generator the runs use, seeded with seed. */
void cs_normal_numbers(uint64_t seed, int64_t count, double *out);

/* ---------------------------------------------------------------------- the loop */
/* A run from the setup's initial state; NULL if memory is short, or for a setup the loop
 * cannot run (cable or parameter counts; winches that wind length with a lag or without
 * their drum; a composite law or a disturbance observer with control at every RK stage:
 * their filters advance once per control period; the PID law without winches that wind
 * length; model predictive control at every RK stage, with an observer, or with a horizon
 * out of range). A sampled PID holds the lengths of its sample and advances its ∫e once per
 * period, ∫e ← ∫e + T d/dt ∫e; at every stage they are states of the RK loop. */
cs_run *cs_run_new(const cs_setup *setup);
void cs_run_free(cs_run *run);
/* Steps from the run's current step k to k_stop − 1, recording each start sample (k = K
 * is the last sample, with no step after it). desired holds [q_d, q̇_d, q̈_d] at the
 * stage times t_k, t_k + dt/2, t_{k+1}, ... from the current step: 2 (k_stop − k) + 1 rows,
 * and under CS_MPC its horizon's beyond: 2 (k_stop − k + (N − 1) P) + 1 rows, P the
 * control period in steps.
 * Returns CS_OK, or a failure code with *failed_step the step whose start time is
 * reported (the run cannot go on after a failure). */
int cs_run_steps(cs_run *run, int64_t k_stop, const double *desired, const cs_record *record,
                 cs_summary *summary, int64_t *failed_step);

/* ------------------------------------------------ cables as they are: statics (docs/cables.md) */
#define CS_CATENARY_SPAN_RTOL 1e-13      /* a catenary meets its span within this × (chord + L0) */
#define CS_CATENARY_MAX_ITERATIONS 60    /* Newton steps per start of a catenary solve */
#define CS_EQUILIBRIUM_WRENCH_RTOL 1e-10 /* an equilibrium's net force within this × (m g + max τ_A) */
#define CS_EQUILIBRIUM_MAX_ITERATIONS 50 /* Newton steps of an equilibrium solve */

/* What the statics return: a cable's end found, bad input (L0, EA or the chord not positive,
 * w < 0, a non-finite value, a start at gimbal lock), a vertical span the cable folds over
 * (slack: its end forces are undefined), a span Newton reaches from no start, and no
 * equilibrium found for the platform. */
enum { CS_STATICS_OK = 0, CS_STATICS_BAD_INPUT = 1, CS_STATICS_FOLDED = 2, CS_STATICS_UNSOLVED = 3,
       CS_STATICS_NO_EQUILIBRIUM = 4 };

/* One cable of unstretched length L0 from A to B at rest (cs_cable_end). */
typedef struct {
    double force[3];                 /* on the platform at A, world frame, N */
    double direction[3];             /* its unit vector: the cable's tangent at A, towards the cable */
    double direction_base[3];        /* the unit tangent at B, from B towards the cable */
    double tension_platform;         /* τ_A, N */
    double tension_base;             /* τ_B, N: τ_A plus the hanging weight's share */
    double stiffness[9];             /* S = −∂force/∂A at fixed B and L0, N/m, symmetric */
    double axial;                    /* dᵀ S d along direction, N/m */
    double horizontal, vertical;     /* (H, V), the force of B's support on the cable; NaN: elastic line */
    double flexibility[4];           /* ∂(h, v)/∂(H, V) (2 × 2, symmetric), m/N; NaN: elastic line */
    int64_t iterations;              /* Newton steps of the catenary solve */
} cs_cable_end;

/* The platform hanging on elastic or catenary cables (every cable one of them). */
typedef struct {
    cs_robot robot;                  /* geometry and gravity (its tensions and method unused) */
    const double *axial_stiffness;   /* (n,) EA, N */
    const double *weight_per_metre;  /* (n,) w, N/m; 0: the elastic line */
    double mass;                     /* m, kg: the weight m g acts at the centre of mass */
    double centre[3];                /* the centre of mass, body frame, from the pose's reference point */
} cs_statics;

/* Irvine's span (h, v) of a cable of unstretched length L0 (m), axial stiffness EA (N) and
 * weight w (N/m, ≥ 0) whose far end B's support pulls it with (H, V) (N). */
void cs_catenary_span(double H, double V, double L0, double ea, double w, double span[2]);

/* ∂(h, v)/∂(H, V) (2 × 2 row-major, symmetric): CS_STATICS_OK, or CS_STATICS_BAD_INPUT where an
 * end carries no tension (undefined there). */
int cs_catenary_flexibility(double H, double V, double L0, double ea, double w, double flexibility[4]);

/* The end force (H, V) at B of a catenary (w > 0) whose ends are (h ≥ 0, v) apart: Newton on
 * the two span equations with the flexibility as Jacobian, H kept positive, each step halved
 * until the span error falls, from `start` (2, a neighbouring solution; NULL or NaN: none),
 * then the stretched elastic line (where the chord exceeds L0) and Peyrot and Goulois'
 * estimate, until one meets the span within CS_CATENARY_SPAN_RTOL (chord + L0); a vertical
 * span in closed form. Returns CS_STATICS_OK, _BAD_INPUT, _FOLDED (vertical and slack) or
 * _UNSOLVED (no start converged); *iterations the Newton steps taken over all starts. */
int cs_catenary_solve(double h, double v, double L0, double ea, double w, const double *start,
                      double force[2], int64_t *iterations);

/* The cable of EA and w (0: the elastic line along the chord, pulling only while stretched)
 * and unstretched length L0 from a to b (world, m) at rest: *end (cs_cable_end), a
 * catenary solved from `start` (H, V) if given (NULL: none). Returns as cs_catenary_solve. */
int cs_solve_cable_end(double ea, double w, const double a[3], const double b[3], double L0,
                       const double *start, cs_cable_end *end);

/* *L0, the unstretched length the cable of EA and w (0: the elastic line, L0 = |b − a| EA/(EA + t))
 * from a to b has when its tension at a is `tension` (N): the length a winch winds. A
 * catenary: Newton on Irvine's two span equations and τ_A = t for (H, V, L0), from the line
 * stretched by its mean tension t + w v/2, on its taut branch (the shorter of the lengths
 * with that tension), converged as cs_catenary_solve and to CS_CATENARY_SPAN_RTOL (t + w L0)
 * in tension. Returns CS_STATICS_OK, _BAD_INPUT (a tension negative or not finite, EA or
 * the chord not positive, w < 0) or _UNSOLVED (too low a tension to hold the cable's weight
 * across its span). */
int cs_unstretched_length(double ea, double w, const double a[3], const double b[3], double tension,
                          double *L0);

/* cs_unstretched_length, and how fast it changes as A moves at a_rate (3, world, m/s; NULL:
 * L0_rate unused) with B and the tension held (the span's equations kept, by their Jacobian;
 * the elastic line's l̇ EA/(EA + t)), and the tension at B there (N); L0_rate and
 * tension_base may be NULL. What winding a catenary for a tension at the platform end needs
 * (sag compensation, cs_winches). Returns as cs_unstretched_length. */
int cs_wound_length(double ea, double w, const double a[3], const double a_rate[3], const double b[3],
                    double tension, double *L0, double *L0_rate, double *tension_base);

/* The platform at pose q on cables of unstretched lengths L0 (n): each cable's end (n;
 * starts (n, 2) each catenary's (H, V) to start from, NULL: none), the net generalised force
 * Q = Σ Jᵢᵀ fᵢ + J_cᵀ (−m g ẑ) (6, q-coordinates: Jᵢ = [I₃ | −R [aᵢ]× P]) and the stiffness
 * K_s = −∂Q/∂q at fixed L0 (6 × 6) with its elastic part Σ kᵢ (Jᵢᵀdᵢ)(Jᵢᵀdᵢ)ᵀ (may be NULL).
 * Returns CS_STATICS_OK or the first failing cable's code, its index in *cable. */
int cs_platform_statics(const cs_statics *statics, const double q[6], const double *lengths,
                        const double *starts, cs_cable_end *ends, double wrench[6], double stiffness[36],
                        double elastic[36], int64_t *cable);

/* Forward kinematics with sag: the static equilibrium pose q for wound lengths L0 (n), by
 * Newton on Q(q) = 0 with K_s as Jacobian, each step halved until |Q| falls, from q (a
 * previous pose: warm) and starts (n, 2, or NULL) for the catenaries' first solve; each
 * trial pose solves its catenaries from the last accepted ones. Converged at |Q| ≤
 * CS_EQUILIBRIUM_WRENCH_RTOL (m g + max τ_A), or at 10³ times that plus the rounding of
 * the lengths (64 ε Σ EA) where no step lowers |Q| or the step is stationary
 * (CS_STATIONARY_STEP_RTOL). Returns CS_STATICS_OK with q, ends (n) there, or a cable's
 * code (*cable its index, −1 for a start at gimbal lock) or CS_STATICS_NO_EQUILIBRIUM with
 * q the last iterate; *iterations Newton steps, *residual |Q| (N, N·m) there. */
int cs_equilibrium(const cs_statics *statics, const double *lengths, const double *starts, double q[6],
                   cs_cable_end *ends, int64_t *iterations, double *residual, int64_t *cable);

#ifdef __cplusplus
}
#endif

#endif
