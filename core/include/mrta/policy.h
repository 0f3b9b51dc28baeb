/* mrta/policy.h — the allocator plugin ABI of mrtasim.
 *
 * This C header is the whole contract between the simulator (the host) and an
 * allocator plugin. It follows the CLAP entry-point pattern: a plugin exports
 * one `extern "C"` function, MRTA_ENTRY_SYMBOL, that returns a pointer to a
 * const table of function pointers. The table starts with `abi_version` and
 * `struct_size`; capabilities added in later minor versions are appended at the
 * end as pointers that may be null. The host refuses a table whose
 * `abi_version` differs from MRTA_ABI_VERSION or whose `struct_size` is smaller
 * than the host needs.
 *
 * Rules both sides keep:
 *  - Only C types cross the boundary: no exceptions, no std:: types, no object
 *    whose destructor lives on the other side. Every plugin entry point must
 *    be noexcept in spirit: it reports failure with a status code. (A C++
 *    exception that escapes one anyway is caught by the host and stops that
 *    allocator's run like an MRTA_ERROR; it remains a bug of the plugin.)
 *  - The plugin never changes the world. It *asks* the host (through
 *    `mrta_host`) to run, postpone, offer, award, assign or enqueue a task; the
 *    host applies the mechanics of the model (docs/model.md, section 5) and
 *    refuses an impossible request with a negative status, which it counts.
 *  - Strings the host passes are valid only during the call. Strings the plugin
 *    returns (`last_error`) stay valid until the next call on that instance.
 *  - One instance serves every robot of one simulation run. Instances are
 *    independent: a host may run several instances, of the same plugin, on
 *    different threads at once, so a plugin keeps no mutable global state.
 */
#ifndef MRTA_POLICY_H
#define MRTA_POLICY_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Bumped when the layout of an existing struct or the meaning of a call
 * changes. Appending an optional function pointer does not bump it. */
#define MRTA_ABI_VERSION 1u

/* Name of the single exported entry point. */
#define MRTA_ENTRY_SYMBOL "mrta_policy_entry"

/* ---- Status codes ------------------------------------------------------ */
typedef int32_t mrta_status;
#define MRTA_OK 0
#define MRTA_ERROR (-1)           /* plugin-side failure; see last_error */
#define MRTA_E_NO_FIT (-2)        /* the task does not fit that robot */
#define MRTA_E_NOT_PENDING (-3)   /* task not undecided in this robot's queue/pool */
#define MRTA_E_OUT_OF_RANGE (-4)  /* receiver not reachable, or not in the area */
#define MRTA_E_NOT_ALLOWED (-5)   /* call not allowed in this kind of turn */
#define MRTA_E_ALREADY_MOVED (-6) /* a transferred task is never offered again */
#define MRTA_E_BAD_ARGUMENT (-7)  /* unknown robot, null pointer, bad flags */
#define MRTA_E_NO_OFFER (-8)      /* award without an open offer for the task */
#define MRTA_E_AT_DEADLINE (-9)   /* transfer at the deadline while disabled */

/* ---- Plain data -------------------------------------------------------- */

/* A task as the plugin sees it. Times are cycles. */
typedef struct mrta_task {
  uint64_t id;      /* unique within a run */
  double cpu;       /* % of a reference robot's CPU (robot capacity units) */
  double mem;       /* % of memory */
  int32_t priority; /* 1 = high, 2 = medium, 3 = low */
  int32_t execution_time;
  int64_t arrival;       /* cycle it arrived */
  int64_t deadline;      /* last cycle it may start: arrival + laxity */
  int32_t postponements; /* j: how many times it was postponed so far */
  int32_t transferred;   /* 1 when it already moved once (never offered again) */
  int32_t robot;         /* robot holding it (queue, reservation or running) */
  /* Flags the host sets (0 from a host or a scenario without GPUs; a plugin
   * building a task keeps it 0): MRTA_TASK_GPU. The name stays for the
   * plugins that copy it. */
  int32_t reserved_;
} mrta_task;

/* In mrta_task.reserved_: the task may run on a GPU (gpu > 0), and it runs
 * faster there or needs one: its needs are what `task_gpu` gives. Set only
 * when the scenario has a GPU robot and a GPU-capable task type. */
#define MRTA_TASK_GPU 1

/* A robot's own resources as it knows them. */
typedef struct mrta_robot_state {
  int32_t robot;
  int32_t area;
  double cpu_capacity, mem_capacity;
  double cpu_running, mem_running;   /* payload of running tasks */
  double cpu_reserved, mem_reserved; /* held for incoming transfers */
  int32_t queued;                    /* tasks in its queue (decided or not) */
  int32_t undecided;                 /* tasks still to decide this cycle */
} mrta_robot_state;

/* A robot's GPU (robot_gpu_state). Units as for the CPU: shares of a
 * reference GPU (100 = one) and % of GPU memory. */
typedef struct mrta_robot_gpu {
  uint32_t struct_size; /* set by the caller: sizeof(mrta_robot_gpu) */
  uint32_t reserved_;   /* keep 0 */
  double capacity;      /* 0: the robot has no GPU */
  double mem_capacity;
  double running, mem_running;   /* of the tasks running on the GPU */
  double reserved, mem_reserved; /* held for transfers placed on the GPU */
} mrta_robot_gpu;

/* Flags of mrta_task_gpu. */
#define MRTA_GPU_CAPABLE 1u /* gpu > 0: may run on a GPU */
#define MRTA_GPU_ONLY 2u    /* runs on a GPU or not at all */
#define MRTA_GPU_ON 4u      /* running or reserved on its robot's GPU */

/* A task's GPU needs (task_gpu). All 0 for a task without them. */
typedef struct mrta_task_gpu {
  uint32_t struct_size; /* set by the caller: sizeof(mrta_task_gpu) */
  uint32_t flags;       /* MRTA_GPU_* */
  double gpu;           /* GPU share while on a GPU */
  double mem;           /* GPU memory while on a GPU */
  double speedup;       /* >= 1 (1 without GPU needs) */
  int32_t gpu_time;     /* its execution time on a GPU: max(1, ceil(time / speedup)) */
  int32_t reserved_;    /* keep 0 */
} mrta_task_gpu;

/* Answer kinds to an offer. */
#define MRTA_ANSWER_NO_BID 0  /* auction: no bid */
#define MRTA_ANSWER_BID 1     /* auction: bid with `value` */
#define MRTA_ANSWER_ACCEPT 2  /* offer: take the task */
#define MRTA_ANSWER_DECLINE 3 /* offer: refuse */

/* Flags on an answer. */
#define MRTA_ANSWER_PREEMPTIVE 1u /* the bid relies on evicting tasks */

typedef struct mrta_answer {
  int32_t robot; /* filled by the host: who answered */
  int32_t kind;  /* MRTA_ANSWER_* */
  double value;  /* the bid; unused for accept/decline */
  uint32_t flags;
  uint32_t reserved_;
} mrta_answer;

/* Flags for run / award / assign. */
#define MRTA_PREEMPT                                                          \
  1u /* evict strictly lower-priority running tasks (model 5.4) until it fits \
      */

/* Task outcome notifications (optional capability `on_event`). */
#define MRTA_EVENT_STARTED 1 /* began running (robot = where) */
#define MRTA_EVENT_COMPLETED 2
#define MRTA_EVENT_FAILED 3      /* missed its deadline */
#define MRTA_EVENT_PREEMPTED 4   /* evicted; back in the queue */
#define MRTA_EVENT_TRANSFERRED 5 /* awarded; reserved on `robot` */
#define MRTA_EVENT_POSTPONED 6
/* Appended kinds (a plugin ignores a kind it does not know; more may be
 * appended): */
#define MRTA_EVENT_LOST 7     /* failed because its robot failed (robot = that robot) */
#define MRTA_EVENT_RETURNED 8 /* a robot failure sent it back to its origin's queue */

typedef struct mrta_event {
  int32_t kind;
  int32_t robot;
  int64_t time;
  mrta_task task;
} mrta_event;

/* Parameter types for the plugin's declared parameters. */
#define MRTA_PARAM_BOOL 1
#define MRTA_PARAM_INT 2
#define MRTA_PARAM_DOUBLE 3 /* an integer value is accepted too */
#define MRTA_PARAM_STRING 4

typedef struct mrta_param_spec {
  const char* name;
  int32_t type;              /* MRTA_PARAM_* */
  const char* default_value; /* as text, for listings */
  const char* description;
} mrta_param_spec;

/* ---- Parameter limits (appended in ABI 1: see mrta_policy.param_limits) -
 * What values a declared parameter accepts. The host checks every value a
 * scenario gives against them before `create`, and reports a value outside
 * them as bad input naming the key. Unset flags mean "no limit". */
#define MRTA_LIMIT_MIN 1u           /* value >= min (MRTA_PARAM_INT: int_min) */
#define MRTA_LIMIT_MAX 2u           /* value <= max (MRTA_PARAM_INT: int_max) */
#define MRTA_LIMIT_MIN_EXCLUSIVE 4u /* with MRTA_LIMIT_MIN: value > min instead */
#define MRTA_LIMIT_MAX_EXCLUSIVE 8u /* with MRTA_LIMIT_MAX: value < max instead */
/* MRTA_PARAM_DOUBLE: nan and +-inf are accepted. Without it the host refuses
 * a non-finite value, also for a plugin that declares no limits at all. */
#define MRTA_LIMIT_NONFINITE 16u

typedef struct mrta_param_limits {
  uint32_t flags;     /* MRTA_LIMIT_* */
  uint32_t reserved_; /* keep 0 */
  /* Bounds of an MRTA_PARAM_INT parameter (exact, as integers). */
  int64_t int_min;
  int64_t int_max;
  /* Bounds of an MRTA_PARAM_DOUBLE parameter. */
  double min;
  double max;
  /* MRTA_PARAM_STRING: the accepted values, n_choices of them (0: any). */
  const char* const* choices;
  size_t n_choices;
} mrta_param_limits;

/* Read-only facts about the run, given at creation. */
typedef struct mrta_run_info {
  int32_t n_robots;
  int32_t n_areas;
  int64_t cycles;
  int64_t warmup;
  int32_t laxity;
  int32_t transfer_at_deadline; /* 1: a task at its deadline may still move */
  uint64_t seed;                /* the allocator's own stream seed */
} mrta_run_info;

/* Opaque handles owned by the host. */
typedef struct mrta_params mrta_params; /* the allocator's scenario table */
typedef struct mrta_turn mrta_turn;     /* one robot's or coordinator's turn */

/* ---- The host's services ----------------------------------------------- */
/* Every pointer is non-null. Functions taking a turn may only be called
 * during that turn, on the thread that made the call: a turn handle is an
 * opaque value, not memory to read, and the host checks it on every service
 * call. A handle used after its call returned (kept for a later turn), or one
 * the host never gave, stops the allocator's run with an error. "Buffer"
 * functions write at most `cap` entries and return the total count available
 * (call again with a larger buffer if needed). */
typedef struct mrta_host {
  uint32_t abi_version;
  uint32_t struct_size;

  /* Parameters (valid during `create` only). Return 1 if the key is set and
   * has that type (an integer also reads as a double), else 0. */
  int32_t (*param_bool)(const mrta_params* p, const char* key, int32_t* out);
  int32_t (*param_int)(const mrta_params* p, const char* key, int64_t* out);
  int32_t (*param_double)(const mrta_params* p, const char* key, double* out);
  /* Copies the string (NUL-terminated, truncated to cap) and returns its
   * length, or -1 when the key is absent or not a string. */
  int64_t (*param_string)(const mrta_params* p, const char* key, char* buf, size_t cap);
  size_t (*param_count)(const mrta_params* p);
  const char* (*param_key)(const mrta_params* p, size_t index);

  /* Facts about the turn. */
  int64_t (*now)(const mrta_turn* t);
  int32_t (*turn_robot)(const mrta_turn* t); /* -1 in a coordinator turn */
  int32_t (*turn_area)(const mrta_turn* t);  /* area of the robot / coordinator */

  /* The robot of a robot turn (or of an offer being answered). In a
   * coordinator turn, any robot of its area. */
  mrta_status (*robot_state)(const mrta_turn* t, int32_t robot, mrta_robot_state* out);
  /* Running tasks of that robot, in start order (oldest first). */
  size_t (*running)(const mrta_turn* t, int32_t robot, mrta_task* buf, size_t cap);
  /* Undecided tasks, in queue order (priority, deadline, arrival): the
   * robot's queue in a robot turn, the area pool in a coordinator turn. */
  size_t (*pending)(const mrta_turn* t, mrta_task* buf, size_t cap);

  /* Robot turn: actions on a pending task of the robot. */
  mrta_status (*run)(mrta_turn* t, uint64_t task, uint32_t flags);
  mrta_status (*postpone)(mrta_turn* t, uint64_t task);
  /* Broadcast the task to every robot in range (the auctioneer excluded).
   * Each answers through the plugin's `answer`. Fills `answers` and returns
   * the number of answers (>= 0), or a negative status. */
  int64_t (*offer)(mrta_turn* t, uint64_t task, mrta_answer* answers, size_t cap);
  /* Transfer the task to `receiver`, one of the last offer's answerers.
   * With MRTA_PREEMPT the receiver first evicts as model 5.4 says. */
  mrta_status (*award)(mrta_turn* t, uint64_t task, int32_t receiver, uint32_t flags);

  /* Coordinator turn: place a pool task on a robot of the area (runs now, no
   * transfer overhead), or queue it on one as postponed. */
  mrta_status (*assign)(mrta_turn* t, uint64_t task, int32_t robot, uint32_t flags);
  mrta_status (*enqueue)(mrta_turn* t, uint64_t task, int32_t robot);
  /* Robots of the coordinator's area, by id (coordinator turns only: a
   * robot does not know who shares its area; elsewhere 0, refused). */
  size_t (*area_robots)(const mrta_turn* t, int32_t* buf, size_t cap);

  /* What running `task` on `robot` with MRTA_PREEMPT would evict (model 5.4):
   * returns 1 and the CPU + memory it frees when eviction can make room, 0
   * when it cannot (or it already fits: then freed = 0). A task that has
   * completed or failed is no longer kept: 0, freed = 0. */
  int32_t (*eviction_cost)(const mrta_turn* t, uint64_t task, int32_t robot, double* freed);

  /* The allocator's own random stream (independent of the environment). */
  uint64_t (*random_u64)(const mrta_turn* t);
  double (*random_unit)(const mrta_turn* t); /* uniform in [0, 1) */

  /* Appended services: check struct_size before use (as for every pointer
   * after this comment in later versions). */
  /* The answers of this turn's open offer, all of them (when the buffer
   * given to `offer` was too small). Returns their count. */
  size_t (*offer_answers)(const mrta_turn* t, mrta_answer* buf, size_t cap);

  /* The context a program gave with the table when it registered an
   * allocator that lives in the program itself (mrta::PluginRegistry::add,
   * mrta/plugins.hpp): how a table shared by several such allocators (the
   * Python package's, for one) tells whose instance `create` makes. Null for
   * a plugin loaded from a file. Valid during `create` only. */
  void* (*create_context)(const mrta_params* p);

  /* The bid function's active load (model 6.2) without listing the tasks:
   * CPU and memory of `robot`'s running tasks summed per priority (index 0
   * = priority 1), in start order, so each sum is bit for bit the one over
   * what `running` lists. Seen as `running` is; MRTA_OK or a refusal. */
  mrta_status (*running_load)(const mrta_turn* t, int32_t robot, double cpu[3], double mem[3]);

  /* ---- Appended: heterogeneous processors (check struct_size) ---------
   * A robot's GPU and a task's GPU needs (docs/model.md, "Heterogeneous
   * processors"). The out structs start with struct_size: the caller sets
   * it to sizeof as it was built, the host writes at most that many bytes
   * (the struct_size field left as is) and refuses one below 8. */
  /* The robot's GPU, seen as robot_state is: capacity 0 when it has none. */
  mrta_status (*robot_gpu_state)(const mrta_turn* t, int32_t robot, struct mrta_robot_gpu* out);
  /* A task's GPU needs, of any task alive (queued, reserved or running);
   * MRTA_E_NOT_PENDING for one that finished or is unknown. */
  mrta_status (*task_gpu)(const mrta_turn* t, uint64_t task, struct mrta_task_gpu* out);
} mrta_host;

/* ---- The plugin's table ------------------------------------------------ */
typedef struct mrta_policy {
  uint32_t abi_version; /* MRTA_ABI_VERSION */
  uint32_t struct_size; /* sizeof(mrta_policy) as the plugin was built */

  const char* name;        /* short name, e.g. "local" */
  const char* description; /* one line */
  const char* version;     /* the plugin's own version text */
  const mrta_param_spec* params;
  size_t n_params;

  /* Required. Creates an instance; on failure returns NULL and writes a
   * NUL-terminated message into err (cap bytes). The host checks the
   * parameter names and types against `params` before calling this. */
  void* (*create)(const mrta_host* host, const mrta_params* params, const mrta_run_info* info,
                  char* err, size_t cap);
  /* Required. Frees an instance. */
  void (*destroy)(void* self);
  /* Required. Message for the last MRTA_ERROR of this instance. */
  const char* (*last_error)(void* self);

  /* Required: a robot's turn in the decide phase (model 1, phase 5). Tasks
   * left undecided are postponed by the host at the end of the phase. */
  mrta_status (*robot_turn)(void* self, mrta_turn* turn);

  /* Optional (may be NULL): answer another robot's offer of `task`. Called
   * inside the offering robot's `offer`; `turn` is the answering robot's. */
  mrta_status (*answer)(void* self, const mrta_turn* turn, const mrta_task* task, int32_t from,
                        mrta_answer* out);
  /* Optional: one area coordinator's turn, run for every area before the
   * robots decide. Non-NULL makes the allocator centralised: the cycle's new
   * tasks go to the coordinator's pool instead of the robots' queues. */
  mrta_status (*coordinator_turn)(void* self, mrta_turn* turn);
  /* Optional: outcome notifications (rewards for a learner). A failure
   * cannot be reported here: see on_event_checked at the end. */
  void (*on_event)(void* self, const mrta_event* event);
  /* Optional: called after the sample phase of every cycle (or
   * end_cycle_checked at the end). */
  void (*end_cycle)(void* self, int64_t time);
  /* Optional: learned state to and from a file. */
  mrta_status (*save_state)(void* self, const char* path);
  mrta_status (*load_state)(void* self, const char* path);

  /* ---- Appended: parameter limits (check struct_size before use) ------ */
  /* Optional (may be NULL): an array parallel to `params`, n_params entries,
   * the limits of params[i] at index i (flags 0: none). A table built
   * against an older header ends before this member: the host then reads it
   * as NULL and only refuses non-finite numbers. */
  const mrta_param_limits* param_limits;

  /* ---- Appended: status-returning event hooks (check struct_size) ----
   * on_event and end_cycle above return nothing, so a plugin cannot report
   * a failure in them. These do: anything but MRTA_OK stops the allocator's
   * run with last_error's message, naming the cycle. A host that knows them
   * calls these instead of on_event / end_cycle whenever they are non-NULL;
   * a plugin may fill both (mrta/policy.hpp does), so that a host built
   * before them still delivers the events. A host reads these only when
   * struct_size covers them. */
  mrta_status (*on_event_checked)(void* self, const mrta_event* event);
  mrta_status (*end_cycle_checked)(void* self, int64_t time);
} mrta_policy;

/* The entry point's type: returns the table, or NULL. */
typedef const mrta_policy* (*mrta_policy_entry_fn)(void);

#ifdef __cplusplus
}
#endif

#endif /* MRTA_POLICY_H */
