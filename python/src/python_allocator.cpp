// A Python class as an allocator: one policy table (mrta/policy.h) whose
// entries call the class's methods with the GIL held. The host treats it as
// any plugin (the same services, the same refusals counted, the same
// checks of its parameters); it only keeps its runs in this process
// (mrta::PluginRegistry::add). A Python exception fails the allocator's
// run with the exception's traceback as the message.
#include "python_allocator.hpp"

#include <mrta/policy.hpp>

#include <pybind11/stl.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace py = pybind11;

namespace mrtasim_python {
namespace {

// One registered class: the table and everything it points to.
struct Registration {
  py::object cls;
  std::string name;
  std::string description;
  std::string version;
  struct Declared {
    std::string name;
    int type = MRTA_PARAM_INT;
    std::string default_text;
    py::object default_value;
  };
  std::vector<Declared> declared;
  std::vector<mrta_param_spec> specs;
  mrta_policy table{};
};

// One instance: the Python object and its methods, looked up once.
struct Instance {
  const mrta_host* host = nullptr;
  py::object object;
  py::object robot_turn;
  py::object answer;
  py::object coordinator_turn;
  py::object on_event;
  py::object end_cycle;
  py::object save_state;
  py::object load_state;
  std::string error;
};

// A turn as Python sees it: mrta::Turn, dead once its call returned, so that
// a turn kept for later says so instead of reaching the host.
class PythonTurn {
 public:
  PythonTurn(const mrta_host* host, mrta_turn* turn) : turn_(host, turn) {}
  mrta::Turn& get() {
    if (!alive_) {
      throw std::runtime_error(
          "this Turn belongs to a call that has returned; use the turn of the current call");
    }
    return turn_;
  }
  void end() { alive_ = false; }

 private:
  mrta::Turn turn_;
  bool alive_ = true;
};

// The exception being handled, as Python prints it: the traceback, then the
// exception's type and message.
std::string traceback_text(py::error_already_set& error) {
  try {
    const py::object lines =
        py::module_::import("traceback")
            .attr("format_exception")(error.type(), error.value(), error.trace());
    std::string text = py::str("").attr("join")(lines).cast<std::string>();
    while (!text.empty() && text.back() == '\n') {
      text.pop_back();
    }
    return text;
  } catch (...) {
    return error.what();
  }
}

void copy_message(const std::string& text, char* buffer, std::size_t cap) {
  if (buffer != nullptr && cap > 0) {
    const std::size_t n = std::min(cap - 1, text.size());
    std::memcpy(buffer, text.data(), n);
    buffer[n] = '\0';
  }
}

}  // namespace

bool interpreter_gone() {
#if PY_VERSION_HEX >= 0x030D0000
  return Py_IsInitialized() == 0 || Py_IsFinalizing() != 0;
#else
  return Py_IsInitialized() == 0 || _Py_IsFinalizing() != 0;
#endif
}

namespace {

// Calls `body` with the GIL held; a Python exception (or a C++ one from a
// binding) becomes the instance's error and MRTA_ERROR. Once the interpreter
// is finalizing, taking the GIL would end this thread in the middle of the
// engine: the call fails instead, touching nothing of Python.
// Keeps one Python thread state for this (engine) thread until it ends:
// without it, every call would make one and delete it, which costs more
// than a turn of a simple allocator (docs/performance.md).
void keep_thread_state() {
  thread_local struct Kept {
    bool kept = false;
    Kept() = default;
    Kept(const Kept&) = delete;
    Kept& operator=(const Kept&) = delete;
    ~Kept() {
      if (kept && !interpreter_gone()) {
        py::gil_scoped_acquire gil;
        gil.dec_ref();  // deleted at the end of this scope
      }
    }
  } state;
  if (!state.kept) {
    py::gil_scoped_acquire gil;
    gil.inc_ref();
    state.kept = true;
  }
}

template <class Body>
mrta_status call_python(Instance& self, const Body& body) {
  if (interpreter_gone()) {
    self.error = "the Python interpreter is shutting down";
    return MRTA_ERROR;
  }
  keep_thread_state();
  const py::gil_scoped_acquire gil;
  try {
    body();
    return MRTA_OK;
  } catch (py::error_already_set& error) {
    self.error = traceback_text(error);
  } catch (const std::exception& error) {
    self.error = error.what();
  }
  return MRTA_ERROR;
}

// Calls `method(turn, args...)` with a Turn that dies when it returns, and
// `use` with what it returned, the GIL still held.
template <class Use, class... Args>
mrta_status turn_call(void* instance, const py::object& method, const mrta_turn* turn,
                      const Use& use, Args&&... args) {
  auto& self = *static_cast<Instance*>(instance);
  return call_python(self, [&] {
    // A turn the plugin may not act in (an answer's) is refused by the host
    // on every action, as for a C++ plugin.
    py::object handle = py::cast(PythonTurn(self.host, const_cast<mrta_turn*>(turn)));
    struct EndTurn {
      py::object& handle;
      ~EndTurn() { handle.cast<PythonTurn&>().end(); }
    } const end_turn{handle};
    use(method(handle, std::forward<Args>(args)...));
  });
}

void ignore_result(const py::object& /*returned*/) {}

// ---- The table's entries ----

void* create(const mrta_host* host, const mrta_params* params, const mrta_run_info* info, char* err,
             std::size_t cap) {
  const bool has_context = host->struct_size >= offsetof(mrta_host, create_context) + sizeof(void*);
  const auto* registration =
      has_context ? static_cast<const Registration*>(host->create_context(params)) : nullptr;
  if (registration == nullptr) {
    copy_message("a Python allocator needs the context it was registered with", err, cap);
    return nullptr;
  }
  const py::gil_scoped_acquire gil;
  try {
    py::dict arguments;
    for (const Registration::Declared& d : registration->declared) {
      const char* key = d.name.c_str();
      py::object value = d.default_value;
      switch (d.type) {
        case MRTA_PARAM_BOOL: {
          std::int32_t v = 0;
          if (host->param_bool(params, key, &v) != 0) {
            value = py::bool_(v != 0);
          }
          break;
        }
        case MRTA_PARAM_INT: {
          std::int64_t v = 0;
          if (host->param_int(params, key, &v) != 0) {
            value = py::int_(v);
          }
          break;
        }
        case MRTA_PARAM_DOUBLE: {
          double v = 0;
          if (host->param_double(params, key, &v) != 0) {
            value = py::float_(v);
          }
          break;
        }
        default: {
          const std::int64_t length = host->param_string(params, key, nullptr, 0);
          if (length >= 0) {
            std::string v(static_cast<std::size_t>(length) + 1, '\0');
            host->param_string(params, key, v.data(), v.size());
            v.resize(static_cast<std::size_t>(length));
            value = py::str(v);
          }
          break;
        }
      }
      arguments[key] = value;
    }
    auto instance = std::make_unique<Instance>();
    instance->host = host;
    instance->object = registration->cls(*info, **arguments);
    const auto method = [&](const char* name) {
      return py::hasattr(instance->object, name) ? instance->object.attr(name) : py::object();
    };
    instance->robot_turn = method("robot_turn");
    instance->answer = method("answer");
    instance->coordinator_turn = method("coordinator_turn");
    instance->on_event = method("on_event");
    instance->end_cycle = method("end_cycle");
    instance->save_state = method("save_state");
    instance->load_state = method("load_state");
    return instance.release();
  } catch (py::error_already_set& error) {
    copy_message(traceback_text(error), err, cap);
  } catch (const std::exception& error) {
    copy_message(error.what(), err, cap);
  }
  return nullptr;
}

void destroy(void* instance) {
  if (interpreter_gone()) {
    return;  // its Python objects go with the interpreter
  }
  const py::gil_scoped_acquire gil;
  delete static_cast<Instance*>(instance);
}

const char* last_error(void* instance) {
  return static_cast<Instance*>(instance)->error.c_str();
}

mrta_status robot_turn(void* instance, mrta_turn* turn) {
  auto& self = *static_cast<Instance*>(instance);
  return turn_call(instance, self.robot_turn, turn, ignore_result);
}

mrta_status coordinator_turn(void* instance, mrta_turn* turn) {
  auto& self = *static_cast<Instance*>(instance);
  return turn_call(instance, self.coordinator_turn, turn, ignore_result);
}

// answer(turn, task, from_robot) returns an Answer, None (no bid), a number
// (a bid of that value) or a bool (accept / decline).
mrta_status answer(void* instance, const mrta_turn* turn, const mrta_task* task, std::int32_t from,
                   mrta_answer* out) {
  auto& self = *static_cast<Instance*>(instance);
  return turn_call(
      instance, self.answer, turn,
      [&](const py::object& returned) {
        mrta_answer result{};
        // NumPy's bool is no Python bool, and would read as a bid of 0 or 1.
        const bool is_bool =
            py::isinstance<py::bool_>(returned) ||
            (py::hasattr(returned, "dtype") &&
             py::str(returned.attr("dtype").attr("kind")).cast<std::string>() == "b");
        if (returned.is_none()) {
          result.kind = MRTA_ANSWER_NO_BID;
        } else if (is_bool) {
          result.kind = py::bool_(returned) ? MRTA_ANSWER_ACCEPT : MRTA_ANSWER_DECLINE;
        } else if (py::isinstance<mrta_answer>(returned)) {
          result = returned.cast<mrta_answer>();
        } else if (PyNumber_Check(returned.ptr()) != 0) {
          result.kind = MRTA_ANSWER_BID;
          result.value = py::float_(returned).cast<double>();
        } else {
          throw py::type_error(
              "answer() must return a mrtasim.Answer, None (no bid), a number (a bid) or a bool "
              "(accept or decline), not " +
              py::str(returned.get_type()).cast<std::string>());
        }
        if (result.kind == MRTA_ANSWER_BID && !std::isfinite(result.value)) {
          throw py::value_error("answer(): a bid must be a finite number, not " +
                                py::repr(py::float_(result.value)).cast<std::string>());
        }
        *out = result;
      },
      *task, from);
}

mrta_status on_event(void* instance, const mrta_event* event) {
  auto& self = *static_cast<Instance*>(instance);
  return call_python(self, [&] { self.on_event(*event); });
}

mrta_status end_cycle(void* instance, std::int64_t time) {
  auto& self = *static_cast<Instance*>(instance);
  return call_python(self, [&] { self.end_cycle(time); });
}

mrta_status save_state(void* instance, const char* path) {
  auto& self = *static_cast<Instance*>(instance);
  return call_python(self, [&] { self.save_state(py::str(path)); });
}

mrta_status load_state(void* instance, const char* path) {
  auto& self = *static_cast<Instance*>(instance);
  return call_python(self, [&] { self.load_state(py::str(path)); });
}

bool has_method(const py::object& cls, const char* name) {
  return py::hasattr(cls, name) && PyCallable_Check(cls.attr(name).ptr()) != 0;
}

// The first line of the class's docstring.
std::string first_line(const py::object& cls) {
  const py::object doc = py::getattr(cls, "__doc__", py::none());
  if (doc.is_none()) {
    return "";
  }
  std::string text = py::str(doc).attr("strip")().cast<std::string>();
  return text.substr(0, text.find('\n'));
}

}  // namespace

void add_python_allocator(mrta::PluginRegistry& registry, const py::object& cls,
                          const std::string& name) {
  if (!has_method(cls, "robot_turn")) {
    throw py::type_error("an allocator class needs a robot_turn(turn) method; " +
                         py::repr(cls).cast<std::string>() + " has none");
  }
  // Deleted with the GIL held, wherever the last run ends; left alone once
  // the interpreter is gone.
  std::shared_ptr<Registration> registration(new Registration(), [](Registration* r) {
    if (!interpreter_gone()) {
      const py::gil_scoped_acquire gil;
      delete r;
    }
  });
  Registration& reg = *registration;
  reg.cls = cls;
  reg.name = name;
  reg.description = first_line(cls);
  reg.version = py::str(py::getattr(cls, "version", py::str("python"))).cast<std::string>();
  const py::object declared = py::getattr(cls, "parameters", py::dict());
  if (!py::isinstance<py::dict>(declared)) {
    throw py::type_error(
        "the `parameters` of an allocator class must be a dict of name -> default");
  }
  for (const auto& [key, value] : declared.cast<py::dict>()) {
    Registration::Declared d;
    d.name = py::str(key).cast<std::string>();
    d.default_value = py::reinterpret_borrow<py::object>(value);
    if (py::isinstance<py::bool_>(value)) {
      d.type = MRTA_PARAM_BOOL;
      d.default_text = value.cast<bool>() ? "true" : "false";
    } else if (py::isinstance<py::int_>(value)) {
      d.type = MRTA_PARAM_INT;
      d.default_text = py::str(value).cast<std::string>();
    } else if (py::isinstance<py::float_>(value)) {
      d.type = MRTA_PARAM_DOUBLE;
      d.default_text = py::repr(value).cast<std::string>();
    } else if (py::isinstance<py::str>(value)) {
      d.type = MRTA_PARAM_STRING;
      d.default_text = value.cast<std::string>();
    } else {
      throw py::type_error("parameter '" + d.name +
                           "' of an allocator class: the default must be a bool, int, float or "
                           "str, not " +
                           py::str(value.get_type()).cast<std::string>());
    }
    reg.declared.push_back(std::move(d));
  }
  for (const Registration::Declared& d : reg.declared) {
    reg.specs.push_back({d.name.c_str(), d.type, d.default_text.c_str(), ""});
  }
  mrta_policy& t = reg.table;
  t.abi_version = MRTA_ABI_VERSION;
  t.struct_size = sizeof(mrta_policy);
  t.name = reg.name.c_str();
  t.description = reg.description.c_str();
  t.version = reg.version.c_str();
  t.params = reg.specs.data();
  t.n_params = reg.specs.size();
  t.create = create;
  t.destroy = destroy;
  t.last_error = last_error;
  t.robot_turn = robot_turn;
  t.answer = has_method(cls, "answer") ? answer : nullptr;
  t.coordinator_turn = has_method(cls, "coordinator_turn") ? coordinator_turn : nullptr;
  t.on_event_checked = has_method(cls, "on_event") ? on_event : nullptr;
  t.end_cycle_checked = has_method(cls, "end_cycle") ? end_cycle : nullptr;
  t.save_state = has_method(cls, "save_state") ? save_state : nullptr;
  t.load_state = has_method(cls, "load_state") ? load_state : nullptr;
  registry.add(t, registration);
}

void bind_allocator_types(py::module_& m) {
  py::class_<mrta_task>(m, "Task", "A task as an allocator sees it (mrta/policy.h, mrta_task).")
      .def_readonly("id", &mrta_task::id)
      .def_readonly("cpu", &mrta_task::cpu)
      .def_readonly("mem", &mrta_task::mem)
      .def_readonly("priority", &mrta_task::priority)
      .def_readonly("execution_time", &mrta_task::execution_time)
      .def_readonly("arrival", &mrta_task::arrival)
      .def_readonly("deadline", &mrta_task::deadline)
      .def_readonly("postponements", &mrta_task::postponements)
      .def_property_readonly("transferred", [](const mrta_task& t) { return t.transferred != 0; })
      .def_readonly("robot", &mrta_task::robot)
      .def("__repr__", [](const mrta_task& t) {
        return "Task(id=" + std::to_string(t.id) +
               ", cpu=" + py::repr(py::float_(t.cpu)).cast<std::string>() +
               ", mem=" + py::repr(py::float_(t.mem)).cast<std::string>() +
               ", priority=" + std::to_string(t.priority) +
               ", deadline=" + std::to_string(t.deadline) + ", robot=" + std::to_string(t.robot) +
               ")";
      });

  py::class_<mrta_robot_state>(m, "RobotState", "A robot's own resources (mrta_robot_state).")
      .def_readonly("robot", &mrta_robot_state::robot)
      .def_readonly("area", &mrta_robot_state::area)
      .def_readonly("cpu_capacity", &mrta_robot_state::cpu_capacity)
      .def_readonly("mem_capacity", &mrta_robot_state::mem_capacity)
      .def_readonly("cpu_running", &mrta_robot_state::cpu_running)
      .def_readonly("mem_running", &mrta_robot_state::mem_running)
      .def_readonly("cpu_reserved", &mrta_robot_state::cpu_reserved)
      .def_readonly("mem_reserved", &mrta_robot_state::mem_reserved)
      .def_readonly("queued", &mrta_robot_state::queued)
      .def_readonly("undecided", &mrta_robot_state::undecided)
      .def_property_readonly("free_cpu", &mrta::Turn::free_cpu,
                             "capacity - running - reserved (model 10)")
      .def_property_readonly("free_mem", &mrta::Turn::free_mem,
                             "capacity - running - reserved (model 10)")
      .def(
          "fits",
          [](const mrta_robot_state& state, const mrta_task& task) {
            return mrta::Turn::fits(state, task);
          },
          py::arg("task"), "The model's fit test (section 2): used + need <= capacity, on both.");

  py::class_<mrta_answer> answer_class(m, "Answer", "An answer to an offer (mrta_answer).");
  answer_class
      .def(py::init([](int kind, double value, bool preemptive) {
             if (kind < MRTA_ANSWER_NO_BID || kind > MRTA_ANSWER_DECLINE) {
               throw py::value_error("Answer kind must be NO_BID, BID, ACCEPT or DECLINE");
             }
             mrta_answer a{};
             a.kind = kind;
             a.value = value;
             a.flags = preemptive ? MRTA_ANSWER_PREEMPTIVE : 0u;
             return a;
           }),
           py::arg("kind"), py::arg("value") = 0.0, py::arg("preemptive") = false)
      .def_readonly("robot", &mrta_answer::robot, "who answered (filled by the host)")
      .def_readonly("kind", &mrta_answer::kind)
      .def_readonly("value", &mrta_answer::value)
      .def_property_readonly(
          "preemptive",
          [](const mrta_answer& a) { return (a.flags & MRTA_ANSWER_PREEMPTIVE) != 0; })
      .def("__repr__", [](const mrta_answer& a) {
        static const char* const kinds[] = {"NO_BID", "BID", "ACCEPT", "DECLINE"};
        const char* kind = a.kind >= 0 && a.kind <= 3 ? kinds[a.kind] : "?";
        return "Answer(robot=" + std::to_string(a.robot) + ", kind=" + kind +
               ", value=" + py::repr(py::float_(a.value)).cast<std::string>() + ")";
      });
  answer_class.attr("NO_BID") = MRTA_ANSWER_NO_BID;
  answer_class.attr("BID") = MRTA_ANSWER_BID;
  answer_class.attr("ACCEPT") = MRTA_ANSWER_ACCEPT;
  answer_class.attr("DECLINE") = MRTA_ANSWER_DECLINE;

  py::class_<mrta_event>(m, "Event", "A task outcome (mrta_event); kind is one of EVENT_*.")
      .def_readonly("kind", &mrta_event::kind)
      .def_readonly("robot", &mrta_event::robot)
      .def_readonly("time", &mrta_event::time)
      .def_readonly("task", &mrta_event::task);

  py::class_<mrta_run_info>(m, "RunInfo", "Facts about the run, given at creation.")
      .def_readonly("n_robots", &mrta_run_info::n_robots)
      .def_readonly("n_areas", &mrta_run_info::n_areas)
      .def_readonly("cycles", &mrta_run_info::cycles)
      .def_readonly("warmup", &mrta_run_info::warmup)
      .def_readonly("laxity", &mrta_run_info::laxity)
      .def_property_readonly("transfer_at_deadline",
                             [](const mrta_run_info& i) { return i.transfer_at_deadline != 0; })
      .def_readonly("seed", &mrta_run_info::seed, "the allocator's own stream seed");

  using T = PythonTurn;
  py::class_<PythonTurn>(m, "Turn",
                         "One robot's turn, its answer to an offer, or an area coordinator's "
                         "turn: the host services of mrta/policy.h. Valid only during the call "
                         "that gave it.")
      .def_property_readonly("now", [](T& t) { return t.get().now(); })
      .def_property_readonly(
          "robot", [](T& t) { return t.get().robot(); },
          "the turn's robot; -1 in a coordinator turn")
      .def_property_readonly("area", [](T& t) { return t.get().area(); })
      .def(
          "state", [](T& t, int robot) { return t.get().state(robot); }, py::arg("robot") = -1,
          "The turn's robot (or, in a coordinator turn, any robot of the area).")
      .def(
          "running", [](T& t, int robot) { return t.get().running(robot); }, py::arg("robot") = -1,
          "Running tasks of the robot, oldest first.")
      .def(
          "pending", [](T& t) { return t.get().pending(); },
          "Undecided tasks in queue order (priority, deadline, arrival): the robot's queue, or "
          "the area pool in a coordinator turn.")
      .def(
          "area_robots", [](T& t) { return t.get().area_robots(); },
          "Robots of the coordinator's area (coordinator turns only).")
      .def(
          "fits", [](T& t, const mrta_task& task, int robot) { return t.get().fits(task, robot); },
          py::arg("task"), py::arg("robot") = -1)
      .def(
          "run",
          [](T& t, const mrta_task& task, bool preempt) { return t.get().run(task, preempt); },
          py::arg("task"), py::arg("preempt") = false,
          "Starts the task now; returns OK or the refusal's status (counted by the host).")
      .def(
          "postpone", [](T& t, const mrta_task& task) { return t.get().postpone(task); },
          py::arg("task"))
      .def(
          "offer", [](T& t, const mrta_task& task) { return t.get().offer(task); }, py::arg("task"),
          "Broadcasts the task to the robots in range; their answers (empty when none, or when "
          "refused: see last_offer_status).")
      .def_property_readonly("last_offer_status", [](T& t) { return t.get().last_offer_status(); })
      .def(
          "award",
          [](T& t, const mrta_task& task, int receiver, bool preempt) {
            return t.get().award(task, receiver, preempt);
          },
          py::arg("task"), py::arg("receiver"), py::arg("preempt") = false)
      .def(
          "assign",
          [](T& t, const mrta_task& task, int robot, bool preempt) {
            return t.get().assign(task, robot, preempt);
          },
          py::arg("task"), py::arg("robot"), py::arg("preempt") = false)
      .def(
          "enqueue",
          [](T& t, const mrta_task& task, int robot) { return t.get().enqueue(task, robot); },
          py::arg("task"), py::arg("robot"))
      .def(
          "eviction_cost",
          [](T& t, const mrta_task& task, int robot) { return t.get().eviction_cost(task, robot); },
          py::arg("task"), py::arg("robot"),
          "CPU + memory preempting for the task on the robot would free; negative when it "
          "cannot make it fit.")
      .def(
          "random_u64", [](T& t) { return t.get().random_u64(); },
          "The allocator's own random stream.")
      .def(
          "random_unit", [](T& t) { return t.get().random_unit(); }, "Uniform in [0, 1).")
      .def(
          "random_below",
          [](T& t, std::size_t n) {
            if (n == 0) {
              throw py::value_error("random_below(n) needs n > 0");
            }
            return t.get().random_below(n);
          },
          py::arg("n"), "Uniform integer in [0, n), as mrta::Turn::random_below.");

  m.attr("OK") = MRTA_OK;
  m.attr("ERROR") = MRTA_ERROR;
  m.attr("E_NO_FIT") = MRTA_E_NO_FIT;
  m.attr("E_NOT_PENDING") = MRTA_E_NOT_PENDING;
  m.attr("E_OUT_OF_RANGE") = MRTA_E_OUT_OF_RANGE;
  m.attr("E_NOT_ALLOWED") = MRTA_E_NOT_ALLOWED;
  m.attr("E_ALREADY_MOVED") = MRTA_E_ALREADY_MOVED;
  m.attr("E_BAD_ARGUMENT") = MRTA_E_BAD_ARGUMENT;
  m.attr("E_NO_OFFER") = MRTA_E_NO_OFFER;
  m.attr("E_AT_DEADLINE") = MRTA_E_AT_DEADLINE;
  m.attr("EVENT_STARTED") = MRTA_EVENT_STARTED;
  m.attr("EVENT_COMPLETED") = MRTA_EVENT_COMPLETED;
  m.attr("EVENT_FAILED") = MRTA_EVENT_FAILED;
  m.attr("EVENT_PREEMPTED") = MRTA_EVENT_PREEMPTED;
  m.attr("EVENT_TRANSFERRED") = MRTA_EVENT_TRANSFERRED;
  m.attr("EVENT_POSTPONED") = MRTA_EVENT_POSTPONED;
  m.attr("EVENT_LOST") = MRTA_EVENT_LOST;
  m.attr("EVENT_RETURNED") = MRTA_EVENT_RETURNED;
}

}  // namespace mrtasim_python
