/*
 * rths/limits.h -- every compile-time capacity of the firmware, in one place.
 *
 * Each capacity fixes the size of static storage in the firmware context; nothing
 * grows at run time.  Override any of them on the compiler command line
 * (e.g. -DRTHS_MAX_DOF=512) and every buffer follows.  The build prints
 * sizeof(rths_exec) so the memory budget is visible (make sizes).
 *
 * Search for "@@" to find every tunable.
 */
#ifndef RTHS_LIMITS_H
#define RTHS_LIMITS_H

/* @@ RTHS_MAX_DOF: degrees of freedom of the numerical substructure.  Dense n x n
 * matrices (M, C, K and the integrator's parameter matrices) are stored at this
 * capacity: memory grows with its square (256 -> 512 KiB per matrix). */
#ifndef RTHS_MAX_DOF
#define RTHS_MAX_DOF 256
#endif

/* @@ RTHS_INT_TANGENT_MAX_DOF: DOFs up to which rths_int_set_tangent (NEWMARK_MOD)
 * refactors the n x n tangent in the step loop (O(n^3): about 3 n^3 flops, ~30 us at
 * n = 32; six n x n scratch matrices in the integrator).  Larger models keep the
 * initial tangent. */
#ifndef RTHS_INT_TANGENT_MAX_DOF
#define RTHS_INT_TANGENT_MAX_DOF 32
#endif

/* @@ RTHS_MAX_ACT: actuators (experimental degrees of freedom) driven per tick. */
#ifndef RTHS_MAX_ACT
#define RTHS_MAX_ACT 8
#endif

/* @@ RTHS_MAX_ELEM: story-shear / damper elements of the numerical substructure. */
#ifndef RTHS_MAX_ELEM
#define RTHS_MAX_ELEM 512
#endif

/* @@ RTHS_ELEM_MAX_PARAMS: parameters per element description (CUREE needs 10). */
#ifndef RTHS_ELEM_MAX_PARAMS
#define RTHS_ELEM_MAX_PARAMS 16
#endif

/* @@ RTHS_MAT_MAX_PARAMS: parameters of one uniaxial material description (fe_mat.h;
 * Hysteretic with the 3-point backbone needs 17). */
#ifndef RTHS_MAT_MAX_PARAMS
#define RTHS_MAT_MAX_PARAMS 20
#endif

/* @@ RTHS_MAT_HIST_WORDS: 8-byte words of history in one material state (fe_mat.h;
 * CUREE/SAWS needs 16).  A material state is 4 + RTHS_MAT_HIST_WORDS doubles (160 B). */
#ifndef RTHS_MAT_HIST_WORDS
#define RTHS_MAT_HIST_WORDS 16
#endif

/* @@ RTHS_SEC_MAX_FIBERS: fibers of one 2D fiber section (fe_section.h). */
#ifndef RTHS_SEC_MAX_FIBERS
#define RTHS_SEC_MAX_FIBERS 256
#endif

/* @@ RTHS_FE_MAX_IP: integration points of one dispBeamColumn / forceBeamColumn
 * (fe_elem.h; OpenSees' Legendre and Lobatto tables go to 10). */
#ifndef RTHS_FE_MAX_IP
#define RTHS_FE_MAX_IP 10
#endif

/* @@ RTHS_FE_FB_MAX_ITER: element iterations per trial of a forceBeamColumn (the fixed
 * count is a per-element parameter <= this; it bounds the trial's run time). */
#ifndef RTHS_FE_FB_MAX_ITER
#define RTHS_FE_FB_MAX_ITER 50
#endif

/* @@ RTHS_MAX_LOADS: load patterns (ground motion, nodal ramps, sine trains, tables). */
#ifndef RTHS_MAX_LOADS
#define RTHS_MAX_LOADS 8
#endif

/* @@ RTHS_MAX_LOAD_SAMPLES: samples of all tabulated loads together (ground-motion
 * records and nodal tables).  131072 samples = 65.5 s at 2 kHz, or a 60 s PEER
 * record at 200 Hz many times over. */
#ifndef RTHS_MAX_LOAD_SAMPLES
#define RTHS_MAX_LOAD_SAMPLES 131072
#endif

/* @@ RTHS_MAX_HIST: past command samples kept for polynomial compensation and
 * multi-rate shaping (order <= 3 needs 4). */
#ifndef RTHS_MAX_HIST
#define RTHS_MAX_HIST 8
#endif

/* @@ RTHS_INT_POOL_MATS: capacity of the integrator's per-step matrices, in padded n x n
 * matrices at RTHS_MAX_DOF (one pool per integrator context: per configuration slot): a
 * budget of RTHS_INT_POOL_MATS * RTHS_INT_PAD(RTHS_MAX_DOF) * RTHS_MAX_DOF doubles.
 * Each kind lays out only what it needs at its n (rths_int_pool_used; the rest of the
 * pool is never written, so never resident on a zero-page context): CR, KR-alpha,
 * MKR-alpha and explicit Newmark with a lumped mass at most 3 matrices, a consistent
 * mass up to 6 (KR / MKR) or 4 (explicit), the modified Newmark (NEWMARK_MOD) up to 6.
 * 3 (issue 17 item 4, memory by need) holds every lumped-mass CR / KR / MKR / explicit
 * kind up to RTHS_MAX_DOF; a kind that needs more fits up to a smaller n (at
 * RTHS_MAX_DOF = 256: 6 matrices n <= 178, 5: n <= 196, 4: n <= 219); beyond it
 * rths_int_prepare refuses it with RTHS_E_CAPACITY and staging names this limit (key
 * integrator.kind).  6 holds every kind at RTHS_MAX_DOF (+1.5 MiB per slot at 256 DOF).
 * Staging also borrows the standby slot's pool for the model's mass and configuration-
 * time matrices M, K_IP, C_IP (3 n x n; NEWMARK_MOD also K_init: 4 n x n, so n <= 221
 * at 3; exec_stage.c): keep it >= 3. */
#ifndef RTHS_INT_POOL_MATS
#define RTHS_INT_POOL_MATS 3
#endif

/* @@ RTHS_MAX_ATS_WINDOW: samples in the ATS least-squares window (q = t_l f_s;
 * 1 s at 4096 Hz). */
#ifndef RTHS_MAX_ATS_WINDOW
#define RTHS_MAX_ATS_WINDOW 4096
#endif

/* @@ RTHS_MAX_FILTER_ORDER: order of the low-pass filters designed at configuration
 * time (ATS uses a 6th-order Butterworth on displacements). */
#ifndef RTHS_MAX_FILTER_ORDER
#define RTHS_MAX_FILTER_ORDER 8
#endif

/* @@ RTHS_TELEM_ARENA: bytes of the telemetry ring between the tick and the
 * communication thread (power of two, >= 4096).  The ring stores by need: each sample
 * holds only the channels its configuration publishes (rths/telem_select.h) plus 16 B
 * (header, sequence number), so its capacity in samples is the arena over the sample's
 * width.  1 MiB at 4096 Hz: the whole table (RTHS_TELEM_CHANNELS = 82 channels at
 * RTHS_MAX_ACT = 8, 672 B: before any configuration) 1560 samples = 0.38 s; a typical
 * subset of 24 channels (208 B) 5041 samples = 1.23 s; 12 channels (an actuator-only
 * configuration, 112 B) 9362 samples = 2.3 s.  The comm thread drains it every 5 ms
 * (docs/target-pc.md); a sample that does not fit is dropped and counted
 * (status.telem_dropped). */
#ifndef RTHS_TELEM_ARENA
#define RTHS_TELEM_ARENA 1048576
#endif


/* @@ RTHS_MAX_MONITOR: monitored DOFs logged in telemetry (channels mon0 ..). */
#ifndef RTHS_MAX_MONITOR
#define RTHS_MAX_MONITOR 6
#endif

/* @@ RTHS_BLOB_MAX: largest configuration blob the target accepts, bytes (a 256-DOF
 * model with 3 dense matrices and a 60 s record at 2 kHz fits with room to spare). */
#ifndef RTHS_BLOB_MAX
#define RTHS_BLOB_MAX (8u * 1024u * 1024u)
#endif

/* @@ RTHS_EMU_MAX_ACT: actuators of one emulated laboratory (hil/emu): = RTHS_MAX_ACT, so
 * every actuator the firmware drives can be emulated. */
#ifndef RTHS_EMU_MAX_ACT
#define RTHS_EMU_MAX_ACT RTHS_MAX_ACT
#endif

/* @@ RTHS_EMU_MAX_DELAY: samples of the emulator's pure-delay FIFO (1 s at 4096 Hz). */
#ifndef RTHS_EMU_MAX_DELAY
#define RTHS_EMU_MAX_DELAY 4096
#endif

/* @@ RTHS_EMU_MAX_FAULTS: scheduled faults of the emulator (sensor and I/O faults together). */
#ifndef RTHS_EMU_MAX_FAULTS
#define RTHS_EMU_MAX_FAULTS 32
#endif

/* @@ RTHS_LTI_MAX_STATES: states of one discrete LTI controller block (rths/lti.h).
 * Per-tick cost grows with its square (A x); 16 fits a robust (H-infinity / mu)
 * controller of a 5th-order plant with weights. */
#ifndef RTHS_LTI_MAX_STATES
#define RTHS_LTI_MAX_STATES 16
#endif

/* @@ RTHS_LTI_MAX_IO: inputs and outputs of one LTI block (e.g. [reference, measured]
 * of one actuator, or the strokes of a multi-actuator setup). */
#ifndef RTHS_LTI_MAX_IO
#define RTHS_LTI_MAX_IO 4
#endif

/* @@ RTHS_LTI_MAX_STAGES: LTI blocks in one cascade, each between its own A/D and D/A
 * (the RTHS benchmark's sample controller uses 2: lead G_T, then PI). */
#ifndef RTHS_LTI_MAX_STAGES
#define RTHS_LTI_MAX_STAGES 4
#endif

/* @@ RTHS_LTI_MAX_STAGE_RECORDS: LTI stage records (lti_stage) in one configuration, over
 * all actuators (each actuator's cascade holds up to RTHS_LTI_MAX_STAGES of them). */
#ifndef RTHS_LTI_MAX_STAGE_RECORDS
#define RTHS_LTI_MAX_STAGE_RECORDS 32
#endif

/* @@ RTHS_SETUP_MAX_DOF: DOFs of one experimental setup (rths/setup.h): planar rigid
 * body, translation x, y and rotation; as many actuators as controlled DOFs. */
#ifndef RTHS_SETUP_MAX_DOF
#define RTHS_SETUP_MAX_DOF 3
#endif

/* @@ RTHS_SETUP_MAX_NEWTON: Newton iterations of the setup's forward kinematics
 * (fixed count per tick; quadratic convergence: 4 reach rounding at 10 degrees). */
#ifndef RTHS_SETUP_MAX_NEWTON
#define RTHS_SETUP_MAX_NEWTON 16
#endif

/* @@ RTHS_SAFE_IND_WINDOW: ticks in the sliding window of the online energy stability
 * indicator (rths/safe_ind.h); 8192 = 2 s at 4096 Hz. */
#ifndef RTHS_SAFE_IND_WINDOW
#define RTHS_SAFE_IND_WINDOW 8192
#endif

#if RTHS_LTI_MAX_STAGE_RECORDS < RTHS_LTI_MAX_STAGES
#error "RTHS_LTI_MAX_STAGE_RECORDS must hold at least one full cascade"
#endif

/* ---- finite-element substructure (fe_model.h) ------------------------------------- */

/* @@ RTHS_FE_MAX_NODES: nodes of an FE model (2D: 3 DOFs each). */
#ifndef RTHS_FE_MAX_NODES
#define RTHS_FE_MAX_NODES 8192
#endif

/* @@ RTHS_FE_MAX_ELEMS: elements of an FE model (all types). */
#ifndef RTHS_FE_MAX_ELEMS
#define RTHS_FE_MAX_ELEMS 8192
#endif

/* @@ RTHS_FE_MAX_MATS: uniaxial materials of an FE model. */
#ifndef RTHS_FE_MAX_MATS
#define RTHS_FE_MAX_MATS 256
#endif

/* @@ RTHS_FE_MAX_SECS: fiber sections of an FE model. */
#ifndef RTHS_FE_MAX_SECS
#define RTHS_FE_MAX_SECS 64
#endif

/* @@ RTHS_FE_MAX_SEC_PARTS: patches, layers and single fibers of all sections together. */
#ifndef RTHS_FE_MAX_SEC_PARTS
#define RTHS_FE_MAX_SEC_PARTS 512
#endif

/* @@ RTHS_FE_MAX_FIBERS: fibers of all sections together (generated at configuration). */
#ifndef RTHS_FE_MAX_FIBERS
#define RTHS_FE_MAX_FIBERS 8192
#endif

/* @@ RTHS_FE_MAX_SLOTS: material states of all elements together (a zeroLength hinge
 * needs 1 per direction, a dispBeamColumn n_ip x fibers); kept twice (committed and
 * trial), 160 B each: 32768 slots = 10 MiB. */
#ifndef RTHS_FE_MAX_SLOTS
#define RTHS_FE_MAX_SLOTS 32768
#endif

/* @@ RTHS_FE_MAX_MPC: multi-point constraints (equalDOF / rigid-diaphragm pairs). */
#ifndef RTHS_FE_MAX_MPC
#define RTHS_FE_MAX_MPC 8192
#endif

/* @@ RTHS_FE_MAX_SERIES: time series (Path, Linear, Constant, Trig). */
#ifndef RTHS_FE_MAX_SERIES
#define RTHS_FE_MAX_SERIES 16
#endif

/* @@ RTHS_FE_MAX_SAMPLES: samples of all Path time series together (a 60 s record at
 * 200 Hz is 12000). */
#ifndef RTHS_FE_MAX_SAMPLES
#define RTHS_FE_MAX_SAMPLES 131072
#endif

/* @@ RTHS_FE_MAX_EXCITE: uniform excitations (one per direction at most is typical). */
#ifndef RTHS_FE_MAX_EXCITE
#define RTHS_FE_MAX_EXCITE 3
#endif

/* @@ RTHS_FE_MAX_PATTERNS: plain load patterns; RTHS_FE_MAX_NODAL_LOADS: their nodal
 * loads together. */
#ifndef RTHS_FE_MAX_PATTERNS
#define RTHS_FE_MAX_PATTERNS 8
#endif
#ifndef RTHS_FE_MAX_NODAL_LOADS
#define RTHS_FE_MAX_NODAL_LOADS 4096
#endif

/* @@ RTHS_FE_MAX_RECORDERS: recorded quantities (telemetry channels of the FE model). */
#ifndef RTHS_FE_MAX_RECORDERS
#define RTHS_FE_MAX_RECORDERS 32
#endif

/* @@ RTHS_FE_MAX_ACT_TERMS: model DOFs in one actuator's DOF combination w. */
#ifndef RTHS_FE_MAX_ACT_TERMS
#define RTHS_FE_MAX_ACT_TERMS 8
#endif

/* @@ RTHS_FE_MAX_REACTION_TERMS: element contributions to all reaction recorders. */
#ifndef RTHS_FE_MAX_REACTION_TERMS
#define RTHS_FE_MAX_REACTION_TERMS 1024
#endif

/* @@ RTHS_SP_MAX_N: equations of a sparse (large-model) system, i.e. the free DOFs of
 * an FE model after fixities and constraints.  Each equation costs ~80 B of symbolic
 * factor and ~20 vectors of 8 B in the model and the sparse integrator.  A 2D frame of
 * 10000 DOF + 1000 hinge DOFs fits. */
#ifndef RTHS_SP_MAX_N
#define RTHS_SP_MAX_N 16384
#endif

/* @@ RTHS_SP_MAX_NNZ: stored entries of one sparse matrix (full symmetric storage, both
 * triangles; 12 B each).  A 2D frame has ~15 per DOF (a node and its 4 neighbours). */
#ifndef RTHS_SP_MAX_NNZ
#define RTHS_SP_MAX_NNZ 524288
#endif

/* @@ RTHS_SP_MAX_FACTOR: entries of a sparse Cholesky factor (supernodal blocks with
 * their amalgamation zeros; 8 B each, plus a 4 B row index at most).  A 2D frame with
 * nested dissection needs ~50-80 per DOF: 1M entries = 8 MiB covers ~13000 DOF.  The
 * sparse integrator keeps two numeric factors of this size (P per step, D at start). */
#ifndef RTHS_SP_MAX_FACTOR
#define RTHS_SP_MAX_FACTOR 1048576
#endif

#if (RTHS_TELEM_ARENA & (RTHS_TELEM_ARENA - 1)) != 0 || RTHS_TELEM_ARENA < 4096
#error "RTHS_TELEM_ARENA must be a power of two >= 4096"
#endif

#endif /* RTHS_LIMITS_H */
