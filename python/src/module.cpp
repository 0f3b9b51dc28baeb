// mrtasim._core: the Python bindings over the public C++ API (docs/python.md).
// C++ stays the engine: every simulation runs in libmrtasim, with the GIL
// released; Python sees scenarios, plugins, results and errors.
#include <mrta/mrtasim.hpp>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstddef>
#include <cstdio>
#include <exception>
#include <functional>
#include <iterator>
#include <list>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <type_traits>
#include <vector>

#include "claims.hpp"
#include "environment.hpp"
#include "python_allocator.hpp"
#include "summary_dict.hpp"

namespace py = pybind11;

namespace {

// ---- Errors: mrta::Error as mrtasim.Error and its subclasses ----

py::object error_class(mrta::ErrorCode code) {
  const py::module_ errors = py::module_::import("mrtasim.errors");
  switch (code) {
    case mrta::ErrorCode::BadInput: return errors.attr("BadInputError");
    case mrta::ErrorCode::PluginFailure: return errors.attr("PluginFailureError");
    case mrta::ErrorCode::Io: return errors.attr("IOFailureError");
    case mrta::ErrorCode::Cancelled: return errors.attr("CancelledError");
    case mrta::ErrorCode::Internal: break;
  }
  return errors.attr("InternalError");
}

// Text from C++ (messages, paths, plugin output) as str, whatever its
// bytes: an undecodable byte must not turn an error into another one.
py::str text(const std::string& bytes) {
  return py::reinterpret_steal<py::str>(
      PyUnicode_DecodeUTF8(bytes.data(), static_cast<Py_ssize_t>(bytes.size()), "replace"));
}

void raise_error(const mrta::Error& error) {
  const mrta::SourceLocation& at = error.location();
  const py::object instance = error_class(error.code())(
      text(error.what()), at.file.empty() ? py::object(py::none()) : py::object(text(at.file)),
      at.line > 0 ? py::object(py::int_(at.line)) : py::object(py::none()),
      at.column > 0 ? py::object(py::int_(at.column)) : py::object(py::none()),
      at.key.empty() ? py::object(py::none()) : py::object(py::str(at.key)));
  PyErr_SetObject(instance.get_type().ptr(), instance.ptr());
}

// ---- Overrides: a dict {key: value} or a list of "key=value" strings ----

std::string toml_value(const py::handle& value) {
  if (py::isinstance<py::bool_>(value)) {
    return value.cast<bool>() ? "true" : "false";
  }
  if (py::isinstance<py::bool_>(value) || py::hasattr(value, "dtype")) {
    // NumPy scalars: their Python value (numpy.bool_ is no bool).
    if (py::hasattr(value, "item") && !py::isinstance<py::bool_>(value)) {
      return toml_value(value.attr("item")());
    }
  }
  if (PyIndex_Check(value.ptr()) != 0) {
    return py::str(py::int_(py::reinterpret_borrow<py::object>(value))).cast<std::string>();
  }
  if (py::isinstance<py::float_>(value)) {
    const double x = value.cast<double>();
    if (std::isnan(x)) {
      return "nan";
    }
    if (std::isinf(x)) {
      return x > 0 ? "inf" : "-inf";
    }
    return py::repr(py::float_(x)).cast<std::string>();
  }
  if (py::isinstance<py::str>(value)) {
    // A TOML basic string: quotes, backslashes and control characters
    // escaped, so the value reaches the scenario unchanged.
    std::string out = "\"";
    for (const char c : value.cast<std::string>()) {
      const auto byte = static_cast<unsigned char>(c);
      if (c == '"' || c == '\\') {
        out += '\\';
        out += c;
      } else if (byte < 0x20 || byte == 0x7f) {
        char escaped[8];
        std::snprintf(escaped, sizeof escaped, "\\u%04X", static_cast<unsigned>(byte));
        out += escaped;
      } else {
        out += c;
      }
    }
    return out + "\"";
  }
  if (py::isinstance<py::list>(value) || py::isinstance<py::tuple>(value)) {
    std::string out = "[";
    bool first = true;
    for (const py::handle item : value) {
      out += (first ? "" : ", ") + toml_value(item);
      first = false;
    }
    return out + "]";
  }
  throw py::type_error("an override value must be a bool, int, float, str or a list of them, not " +
                       py::str(value.get_type()).cast<std::string>());
}

std::vector<std::string> overrides_of(const py::object& set) {
  std::vector<std::string> out;
  if (set.is_none()) {
    return out;
  }
  if (py::isinstance<py::dict>(set)) {
    for (const auto& [key, value] : set.cast<py::dict>()) {
      out.push_back(py::str(key).cast<std::string>() + "=" + toml_value(value));
    }
    return out;
  }
  if (py::isinstance<py::str>(set)) {
    out.push_back(set.cast<std::string>());  // one "key=value"
    return out;
  }
  for (const py::handle item : set) {
    out.push_back(item.cast<std::string>());
  }
  return out;
}

// One registry for the module: plugins are loaded once and shared.
const mrta::PluginRegistry& registry() {
  static const mrta::PluginRegistry plugins;
  return plugins;
}

// `also_allocators`: names whose tables are allocators' too (the Python
// allocators of a run), beside the plugins'.
mrta::Scenario load(const std::filesystem::path& path, const py::object& set,
                    const std::vector<std::string>& also_allocators = {}) {
  mrta::ScenarioOptions options = mrta::scenario_options(registry(), overrides_of(set));
  if (!also_allocators.empty()) {
    options.is_allocator = [plugins = options.is_allocator,
                            also_allocators](std::string_view name) {
      return std::find(also_allocators.begin(), also_allocators.end(), name) !=
                 also_allocators.end() ||
             plugins(name);
    };
  }
  return mrta::load_scenario(path, options);
}

// ---- Running with the GIL released, Ctrl-C cancelling through the token ----

// The work in progress, so that the interpreter's exit can cancel it and
// wait for it (mrtasim/__init__.py registers cancel_all with atexit): a run
// left going in a daemon thread would otherwise meet a finalized
// interpreter, and unloaded plugins.
struct ActiveWork {
  std::mutex mutex;
  std::condition_variable idle;
  std::list<mrta::CancellationToken> tokens;
};
ActiveWork& active_work() {
  static auto* work = new ActiveWork();  // never destroyed: used at exit
  return *work;
}

void cancel_all(double timeout_seconds) {
  ActiveWork& work = active_work();
  const py::gil_scoped_release release;
  std::unique_lock lock(work.mutex);
  for (const mrta::CancellationToken& token : work.tokens) {
    token.cancel();
  }
  work.idle.wait_for(lock, std::chrono::duration<double>(timeout_seconds),
                     [&] { return work.tokens.empty(); });
}

// Calls `body` (which does not throw) without the GIL, then takes it back,
// unless the interpreter began finalizing meanwhile: Python would end this
// thread (a daemon thread still in run() at exit) while it takes the GIL,
// in the middle of C++ frames, which aborts the process; it waits for the
// process to end instead.
template <class Body>
auto without_gil(const Body& body) {
  PyThreadState* state = PyEval_SaveThread();
  auto value = body();
  while (mrtasim_python::interpreter_gone()) {
    std::this_thread::sleep_for(std::chrono::hours(1));
  }
  PyEval_RestoreThread(state);
  return value;
}

// Runs `work` on a thread of its own while this (the Python) thread waits
// without the GIL, looking for signals every 50 ms: a KeyboardInterrupt (or
// any exception a signal handler raises) cancels the work through `cancel`
// and is raised once the work has stopped. Signals while it stops are
// dropped: the first one is the one raised.
template <class Result>
Result run_interruptible(const mrta::CancellationToken& cancel,
                         const std::function<Result()>& work) {
  ActiveWork& registry_of_work = active_work();
  std::list<mrta::CancellationToken>::iterator registered;
  {
    const std::lock_guard lock(registry_of_work.mutex);
    registered = registry_of_work.tokens.insert(registry_of_work.tokens.end(), cancel);
  }
  std::optional<Result> result;
  std::exception_ptr failure;
  std::mutex mutex;
  std::condition_variable finished;
  bool done = false;
  std::thread worker([&] {
    // One Python thread state for the whole run, which the calls of Python
    // allocators on this thread (jobs = 1) take up: without it, each call
    // would make one and delete it, 50 us per robot turn (docs/performance.md).
    if (!mrtasim_python::interpreter_gone()) {
      py::gil_scoped_acquire keep;
      keep.inc_ref();
    }
    try {
      result.emplace(work());
    } catch (...) {
      failure = std::current_exception();
    }
    // At exit (a run cancelled by _cancel_all that outlived its wait) the
    // thread state is left to the process's end: taking the GIL then would
    // end this thread.
    if (!mrtasim_python::interpreter_gone()) {
      py::gil_scoped_acquire drop;
      drop.dec_ref();  // deleted at the end of this scope
    }
    const std::lock_guard lock(mutex);
    done = true;
    finished.notify_all();
  });
  std::optional<py::error_already_set> interrupt;
  for (;;) {
    if (without_gil([&] {
          std::unique_lock lock(mutex);
          return finished.wait_for(lock, std::chrono::milliseconds(50), [&] { return done; });
        })) {
      break;
    }
    if (PyErr_CheckSignals() != 0) {
      if (!interrupt) {
        interrupt.emplace();  // takes the pending exception
        cancel.cancel();
      } else {
        PyErr_Clear();
      }
    }
  }
  without_gil([&] {
    worker.join();
    const std::lock_guard lock(registry_of_work.mutex);
    registry_of_work.tokens.erase(registered);
    registry_of_work.idle.notify_all();
    return true;
  });
  if (interrupt) {
    throw *interrupt;
  }
  if (failure) {
    std::rethrow_exception(failure);
  }
  return std::move(*result);
}

// A progress line on stderr at every tenth of the runs (no GIL needed).
mrta::ProgressCallback progress_printer(bool enabled) {
  if (!enabled) {
    return {};
  }
  auto last = std::make_shared<std::size_t>(0);
  return [last](const mrta::ProgressUpdate& update) {
    const std::size_t decile = update.done * 10 / update.total;
    if (decile > *last || update.done == update.total) {
      *last = decile;
      std::fprintf(stderr, "mrtasim: %zu/%zu runs\n", update.done, update.total);
    }
  };
}

// ---- Results ----

// What mrtasim.run gives: the scenario it ran and every run's values.
struct Result {
  mrta::Scenario scenario;
  mrta::ExperimentResult result;
};

py::dtype cycle_dtype(std::uint32_t extensions) {
  // The layout of mrta::CycleRecord, field by field, so that cycles() is a
  // view of the records without a copy.
  using R = mrta::CycleRecord;
  // Every field below, 8 bytes each, and nothing else: a new member of
  // CycleRecord must be added here too (a test compares the rows with
  // cycles.csv).
  static_assert(sizeof(R) == std::size_t{26} * 8 && std::is_standard_layout_v<R>,
                "CycleRecord changed: update the NumPy dtype of Result.cycles");
  py::list names;
  py::list formats;
  py::list offsets;
  const auto field = [&](const char* name, const char* format, std::size_t offset) {
    names.append(name);
    formats.append(format);
    offsets.append(offset);
  };
  field("cycle", "<i8", offsetof(R, cycle));
  field("arrived", "<u8", offsetof(R, arrived));
  field("completed_1", "<u8", offsetof(R, completed));
  field("completed_2", "<u8", offsetof(R, completed) + 8);
  field("completed_3", "<u8", offsetof(R, completed) + 16);
  field("failed_1", "<u8", offsetof(R, failed));
  field("failed_2", "<u8", offsetof(R, failed) + 8);
  field("failed_3", "<u8", offsetof(R, failed) + 16);
  field("queued", "<u8", offsetof(R, queued));
  field("reserved", "<u8", offsetof(R, reserved));
  field("running", "<u8", offsetof(R, running));
  field("cpu_payload", "<f8", offsetof(R, cpu_payload));
  field("cpu_overhead", "<f8", offsetof(R, cpu_overhead));
  field("mem_payload", "<f8", offsetof(R, mem_payload));
  field("mem_overhead", "<f8", offsetof(R, mem_overhead));
  field("transfers_succeeded", "<u8", offsetof(R, transfers_succeeded));
  field("transfers_failed", "<u8", offsetof(R, transfers_failed));
  field("own_wins", "<u8", offsetof(R, own_wins));
  field("preemptions", "<u8", offsetof(R, preemptions));
  field("messages", "<u8", offsetof(R, messages));
  field("invalid_actions", "<u8", offsetof(R, invalid_actions));
  // The extensions' columns, as cycles.csv has them: only when the
  // scenario turns the extension on.
  if ((extensions & mrta::kExtensionFaults) != 0) {
    field("robots_up", "<u8", offsetof(R, robots_up));
    field("lost", "<u8", offsetof(R, lost));
    field("returned", "<u8", offsetof(R, returned));
  }
  if ((extensions & mrta::kExtensionMessages) != 0) {
    field("messages_delivered", "<u8", offsetof(R, messages_delivered));
    field("messages_late", "<u8", offsetof(R, messages_late));
  }
  py::dict spec;
  spec["names"] = names;
  spec["formats"] = formats;
  spec["offsets"] = offsets;
  spec["itemsize"] = sizeof(R);
  return py::dtype::from_args(spec);
}

std::size_t allocator_index(const Result& r, const std::string& name) {
  for (std::size_t a = 0; a < r.result.allocators.size(); ++a) {
    if (r.result.allocators[a] == name) {
      return a;
    }
  }
  throw py::key_error("no allocator '" + name + "' in this result");
}

using mrtasim_python::summary_dict;

py::dict estimate_dict(const std::optional<mrta::Estimate>& e) {
  py::dict out;
  out["n"] = e ? e->n : 0;
  out["mean"] = e ? py::object(py::float_(e->mean)) : py::none();
  out["sd"] = e ? py::object(py::float_(e->sd)) : py::none();
  out["ci95_low"] = e ? py::object(py::float_(e->ci95_low)) : py::none();
  out["ci95_high"] = e ? py::object(py::float_(e->ci95_high)) : py::none();
  return out;
}

// Selects `allocators` (by name) among the scenario's tables, listed or not.
void select_allocators(mrta::Scenario& scenario, const std::vector<std::string>& names) {
  std::vector<mrta::AllocatorSpec> all = scenario.allocators;
  all.insert(all.end(), scenario.unlisted_allocators.begin(), scenario.unlisted_allocators.end());
  std::vector<mrta::AllocatorSpec> listed;
  for (const std::string& name : names) {
    const auto found = std::find_if(all.begin(), all.end(),
                                    [&](const mrta::AllocatorSpec& s) { return s.name == name; });
    if (found != all.end()) {
      listed.push_back(*found);
    } else {
      mrta::AllocatorSpec spec;
      spec.name = name;
      spec.plugin = name;
      listed.push_back(spec);
    }
  }
  std::vector<mrta::AllocatorSpec> unlisted;
  for (const mrta::AllocatorSpec& spec : all) {
    if (std::find(names.begin(), names.end(), spec.name) == names.end()) {
      unlisted.push_back(spec);
    }
  }
  scenario.allocators = std::move(listed);
  scenario.unlisted_allocators = std::move(unlisted);
}

// The parameters of a Python allocator given to run() as {key: value}.
std::vector<mrta::Param> python_parameters(const py::dict& values, const std::string& name) {
  std::vector<mrta::Param> params;
  for (const auto& [key, value] : values) {
    mrta::Param p;
    p.key = py::str(key).cast<std::string>();
    p.where = "allocators=";
    if (py::isinstance<py::bool_>(value)) {
      p.type = mrta::Param::Type::Bool;
      p.as_bool = value.cast<bool>();
    } else if (PyIndex_Check(value.ptr()) != 0) {
      p.type = mrta::Param::Type::Int;
      p.as_int = py::int_(py::reinterpret_borrow<py::object>(value)).cast<std::int64_t>();
      p.as_double = static_cast<double>(p.as_int);
    } else if (py::isinstance<py::float_>(value)) {
      p.type = mrta::Param::Type::Double;
      p.as_double = value.cast<double>();
    } else if (py::isinstance<py::str>(value)) {
      p.type = mrta::Param::Type::String;
      p.as_string = value.cast<std::string>();
    } else {
      throw py::type_error("parameter '" + p.key + "' of allocator '" + name +
                           "' must be a bool, int, float or str, not " +
                           py::str(value.get_type()).cast<std::string>());
    }
    params.push_back(std::move(p));
  }
  return params;
}

}  // namespace

PYBIND11_MODULE(_core, m) {
  m.doc() = "The C++ core of mrtasim (libmrtasim); use the mrtasim package.";
  m.attr("__version__") = mrta::library_version();
  m.attr("FORMAT_VERSION") = mrta::kSummaryFormatVersion;
  mrtasim_python::bind_allocator_types(m);
  mrtasim_python::bind_environment(m);
  {
    py::list names;
    for (const mrta::MetricInfo& metric : mrta::summary_metrics()) {
      names.append(metric.name);
    }
    // Every metric, the extensions' included (Result.metric_names(): those a
    // scenario's runs.csv has).
    m.attr("SUMMARY_METRICS") = py::tuple(names);
  }

  py::register_exception_translator([](std::exception_ptr failure) {
    try {
      if (failure) {
        std::rethrow_exception(failure);
      }
    } catch (const mrta::Error& error) {
      raise_error(error);
    }
  });

  py::class_<mrta::Scenario>(m, "Scenario",
                             "A scenario (docs/scenarios.md) as a value: read it, change its "
                             "simple fields, run it.")
      .def_static(
          "load",
          [](const std::filesystem::path& path, const py::object& set) { return load(path, set); },
          py::arg("path"), py::arg("set") = py::none(),
          "Reads a scenario file; `set` overrides keys as `--set` does: a dict "
          "{key: value} or a list of 'key=value' strings.")
      .def_static(
          "from_toml",
          [](const std::string& text, const std::string& name, const py::object& set) {
            return mrta::parse_scenario(text, name,
                                        mrta::scenario_options(registry(), overrides_of(set)));
          },
          py::arg("text"), py::arg("name") = "<string>", py::arg("set") = py::none(),
          "Reads a scenario from TOML text; `name` stands for the file in messages.")
      .def_readwrite("name", &mrta::Scenario::name)
      .def_readwrite("description", &mrta::Scenario::description)
      .def_readwrite("seed", &mrta::Scenario::seed)
      .def_readwrite("cycles", &mrta::Scenario::cycles)
      .def_readwrite("warmup", &mrta::Scenario::warmup)
      .def_readwrite("replications", &mrta::Scenario::replications)
      .def_property_readonly("file",
                             [](const mrta::Scenario& s) {
                               return s.file.empty() ? py::object(py::none())
                                                     : py::object(text(s.file.string()));
                             })
      .def_property_readonly("robots", [](const mrta::Scenario& s) { return s.robots.size(); })
      .def_property_readonly("areas", [](const mrta::Scenario& s) { return s.n_areas; })
      .def_property_readonly("allocators",
                             [](const mrta::Scenario& s) {
                               std::vector<std::string> names;
                               for (const auto& spec : s.allocators) {
                                 names.push_back(spec.name);
                               }
                               return names;
                             })
      .def("__repr__", [](const mrta::Scenario& s) {
        return "<mrtasim.Scenario '" + s.name + "': " + std::to_string(s.robots.size()) +
               " robots, " + std::to_string(s.cycles) + " cycles>";
      });

  m.def(
      "plugins",
      [] {
        py::list out;
        for (const mrta::PluginDescription& p : registry().list()) {
          py::dict d;
          d["file"] = p.file.string();
          if (!p.usable()) {
            d["error"] = p.error;
            out.append(d);
            continue;
          }
          d["name"] = p.name;
          d["version"] = p.version;
          d["description"] = p.description;
          d["abi_version"] = p.abi_version;
          py::list capabilities;
          capabilities.append("robot_turn");
          if (p.answers_offers) {
            capabilities.append("answer");
          }
          if (p.coordinator) {
            capabilities.append("coordinator_turn");
          }
          if (p.events) {
            capabilities.append("on_event");
          }
          if (p.state) {
            capabilities.append("state");
          }
          d["capabilities"] = capabilities;
          py::list parameters;
          for (const mrta::ParameterInfo& q : p.parameters) {
            py::dict qd;
            qd["name"] = q.name;
            qd["type"] = q.type;
            qd["default"] = q.has_default ? py::object(py::str(q.default_value)) : py::none();
            qd["limits"] = q.limits;
            qd["description"] = q.description;
            parameters.append(qd);
          }
          d["parameters"] = parameters;
          out.append(d);
        }
        return out;
      },
      "The allocator plugins found, with their parameters and capabilities.");

  m.def("_cancel_all", &cancel_all, py::arg("timeout_seconds") = 30.0,
        "Cancels the work in progress and waits for it (at the interpreter's exit).");

  m.def(
      "search_path",
      [] {
        std::vector<std::string> out;
        for (const auto& dir : registry().search_path()) {
          out.push_back(dir.string());
        }
        return out;
      },
      "The folders searched for plugins, in order.");

  py::class_<Result, std::shared_ptr<Result>>(m, "Result", "Every run of mrtasim.run.")
      .def_property_readonly("scenario", [](const Result& r) { return r.scenario; })
      .def_property_readonly("allocators", [](const Result& r) { return r.result.allocators; })
      .def_property_readonly("seeds", [](const Result& r) { return r.result.seeds; })
      .def_property_readonly("replications",
                             [](const Result& r) { return r.result.replications(); })
      .def_property_readonly("cancelled", [](const Result& r) { return r.result.cancelled; })
      .def_property_readonly("failures",
                             [](const Result& r) {
                               py::list out;
                               for (const mrta::RunFailure& f : r.result.failures) {
                                 py::dict d;
                                 d["replication"] = f.replication;
                                 d["allocator"] = r.result.allocators.at(f.allocator);
                                 d["message"] = text(f.message);
                                 out.append(d);
                               }
                               return out;
                             })
      .def(
          "summaries",
          [](const Result& r) {
            py::list out;
            for (std::size_t rep = 0; rep < r.result.runs.size(); ++rep) {
              for (std::size_t a = 0; a < r.result.runs[rep].size(); ++a) {
                if (const auto& run = r.result.runs[rep][a]) {
                  py::dict d = summary_dict(*run, mrta::active_extensions(r.scenario));
                  d["replication"] = rep;
                  d["seed"] = r.result.seeds[rep];
                  d["allocator"] = r.result.allocators[a];
                  out.append(d);
                }
              }
            }
            return out;
          },
          "One dict per finished run: replication, seed, allocator and the summary metrics "
          "(runs.csv's columns).")
      .def(
          "summary",
          [](const Result& r, const std::string& allocator, std::size_t replication) {
            const std::size_t a = allocator_index(r, allocator);
            if (replication >= r.result.runs.size() || !r.result.runs[replication][a]) {
              throw py::key_error("no finished run of '" + allocator + "' in replication " +
                                  std::to_string(replication));
            }
            return summary_dict(*r.result.runs[replication][a],
                                mrta::active_extensions(r.scenario));
          },
          py::arg("allocator"), py::arg("replication") = 0)
      .def(
          "diagnostics",
          [](const Result& r, const std::string& allocator, std::size_t replication) {
            const std::size_t a = allocator_index(r, allocator);
            if (replication >= r.result.runs.size() || !r.result.runs[replication][a]) {
              throw py::key_error("no finished run of '" + allocator + "' in replication " +
                                  std::to_string(replication));
            }
            const mrta::Diagnostics& d = r.result.runs[replication][a]->diagnostics;
            static const char* const names[] = {"other",
                                                "MRTA_ERROR",
                                                "MRTA_E_NO_FIT",
                                                "MRTA_E_NOT_PENDING",
                                                "MRTA_E_OUT_OF_RANGE",
                                                "MRTA_E_NOT_ALLOWED",
                                                "MRTA_E_ALREADY_MOVED",
                                                "MRTA_E_BAD_ARGUMENT",
                                                "MRTA_E_NO_OFFER",
                                                "MRTA_E_AT_DEADLINE"};
            static_assert(std::size(names) == mrta::Diagnostics::kCodes);
            py::dict refused;
            for (std::size_t i = 0; i < mrta::Diagnostics::kCodes; ++i) {
              if (d.refused[i] != 0) {
                refused[names[i]] = d.refused[i];
              }
            }
            py::dict out;
            out["refused"] = refused;
            out["refused_total"] = d.refused_total();
            out["offers_without_answer"] = d.offers_without_answer;
            if (d.first_refusal) {
              py::dict first;
              first["cycle"] = d.first_refusal->cycle;
              first["turn"] = d.first_refusal->turn;
              first["robot"] = d.first_refusal->robot;
              first["area"] = d.first_refusal->area;
              first["service"] = d.first_refusal->service;
              first["status"] = d.first_refusal->status;
              out["first_refusal"] = first;
            } else {
              out["first_refusal"] = py::none();
            }
            out["warnings"] = d.warnings(allocator, 1);
            return out;
          },
          py::arg("allocator"), py::arg("replication") = 0,
          "What the run noticed about the allocator that is no result of the model: the host's "
          "refusals by status (refused_total, first_refusal), offers made without an answer, "
          "and the warnings the command line prints.")
      .def(
          "cycles",
          [](const std::shared_ptr<Result>& r, const std::string& allocator,
             std::size_t replication) {
            const std::size_t a = allocator_index(*r, allocator);
            if (replication >= r->result.runs.size() || !r->result.runs[replication][a]) {
              throw py::key_error("no finished run of '" + allocator + "' in replication " +
                                  std::to_string(replication));
            }
            const std::vector<mrta::CycleRecord>& cycles = r->result.runs[replication][a]->cycles;
            // A view of the records, kept alive by the result: no copy.
            py::array view(cycle_dtype(mrta::active_extensions(r->scenario)), {cycles.size()},
                           {sizeof(mrta::CycleRecord)}, cycles.data(), py::cast(r));
            py::detail::array_proxy(view.ptr())->flags &=
                ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
            return view;
          },
          py::arg("allocator"), py::arg("replication") = 0,
          "The per-cycle records of one run as a NumPy structured array (a read-only view, "
          "no copy; cycles.csv's columns).")
      .def(
          "aggregates",
          [](const Result& r) {
            const mrta::Aggregates aggregates = r.result.aggregates();
            py::list out;
            const auto& metrics = mrta::summary_metrics();
            const auto& shown = mrta::shown_metrics(mrta::active_extensions(r.scenario));
            for (std::size_t a = 0; a < aggregates.allocators.size(); ++a) {
              for (const std::size_t k : shown) {
                py::dict d = estimate_dict(aggregates.estimates[a][k]);
                d["allocator"] = aggregates.allocators[a];
                d["metric"] = metrics[k].name;
                out.append(d);
              }
            }
            return out;
          },
          "Mean, sd and 95% interval per (allocator, metric): aggregate.csv as dicts.")
      .def(
          "paired",
          [](const Result& r) {
            const mrta::Aggregates aggregates = r.result.aggregates();
            py::list out;
            const auto& metrics = mrta::summary_metrics();
            const auto& shown = mrta::shown_metrics(mrta::active_extensions(r.scenario));
            for (const auto& pair : aggregates.pairs) {
              for (const std::size_t k : shown) {
                const auto& p = pair.differences[k];
                py::dict d = estimate_dict(p ? std::optional(p->difference) : std::nullopt);
                d["allocator_a"] = aggregates.allocators[pair.a];
                d["allocator_b"] = aggregates.allocators[pair.b];
                d["metric"] = metrics[k].name;
                d["welch_ci95_low"] = p ? py::object(py::float_(p->welch_ci95_low)) : py::none();
                d["welch_ci95_high"] = p ? py::object(py::float_(p->welch_ci95_high)) : py::none();
                out.append(d);
              }
            }
            return out;
          },
          "Paired differences a - b per pair and metric: paired.csv as dicts.")
      .def(
          "metric_names",
          [](const Result& r) {
            py::list names;
            for (const std::size_t k : mrta::shown_metrics(mrta::active_extensions(r.scenario))) {
              names.append(mrta::summary_metrics()[k].name);
            }
            return names;
          },
          "The metric columns of runs.csv for this scenario: SUMMARY_METRICS without those of "
          "the extensions it leaves off.")
      .def(
          "table", [](const Result& r) { return mrta::results_table(r.scenario, r.result); },
          "The console table of `mrtasim run`.")
      .def(
          "files",
          [](const Result& r) {
            py::dict out;
            for (const mrta::OutputFile& f : mrta::result_files(r.scenario, r.result)) {
              out[py::str(f.name)] = f.content;
            }
            return out;
          },
          "The result files of `mrtasim run` as {name: text}.")
      .def(
          "write",
          [](const Result& r, const std::filesystem::path& dir) {
            const std::vector<mrta::OutputFile> files = mrta::result_files(r.scenario, r.result);
            std::error_code error;
            std::filesystem::create_directories(dir, error);
            if (error) {
              throw mrta::Error(mrta::ErrorCode::Io,
                                dir.string() + ": cannot make the directory: " + error.message());
            }
            // As `mrtasim run` does: a cycles_all.csv of an earlier
            // replicated run would not belong to these results.
            if (r.result.replications() == 1) {
              std::filesystem::remove(dir / "cycles_all.csv", error);
            }
            mrta::write_files(dir, files);
          },
          py::arg("dir"), "Writes the result files into `dir` (made if missing), atomically.");

  m.def(
      "_run",
      [](const py::object& scenario, const py::object& allocators, const py::object& replications,
         std::size_t jobs, bool timing, bool progress, bool contain_failures,
         std::uint64_t max_memory, const py::object& set, const py::list& python_allocators) {
        auto result = std::make_shared<Result>();
        std::vector<std::string> python_names;
        for (const py::handle entry : python_allocators) {
          python_names.push_back(entry.cast<py::tuple>()[0].cast<std::string>());
        }
        if (py::isinstance<mrta::Scenario>(scenario)) {
          result->scenario = scenario.cast<mrta::Scenario>();
          if (!overrides_of(set).empty()) {
            throw py::value_error(
                "set= applies when the scenario is a path; change the "
                "Scenario's fields instead");
          }
        } else {
          result->scenario = load(scenario.cast<std::filesystem::path>(), set, python_names);
        }
        if (!allocators.is_none()) {
          select_allocators(result->scenario, allocators.cast<std::vector<std::string>>());
        }
        // Allocators written in Python: registered with a registry of this
        // run's own (the module's is shared by every call), their
        // parameters set on their specs.
        std::optional<mrta::PluginRegistry> own;
        if (!python_allocators.empty()) {
          own.emplace(registry().search_path());
          for (const py::handle entry : python_allocators) {
            const auto item = entry.cast<py::tuple>();
            const auto name = item[0].cast<std::string>();
            mrtasim_python::add_python_allocator(*own, item[1], name);
            for (mrta::AllocatorSpec& spec : result->scenario.allocators) {
              if (spec.name != name) {
                continue;
              }
              // A table of the scenario with this name gives the class its
              // parameters (run()'s win); it cannot name another plugin.
              if (spec.plugin != name) {
                throw mrta::Error(
                    mrta::ErrorCode::BadInput,
                    (spec.where.empty() ? "" : spec.where + ": ") + name +
                        ": the allocator is a Python class in run(), but its table names the "
                        "plugin '" +
                        spec.plugin + "'");
              }
              for (mrta::Param& given : python_parameters(item[2].cast<py::dict>(), name)) {
                const auto same =
                    std::find_if(spec.params.begin(), spec.params.end(),
                                 [&](const mrta::Param& p) { return p.key == given.key; });
                if (same != spec.params.end()) {
                  *same = std::move(given);
                } else {
                  spec.params.push_back(std::move(given));
                }
              }
            }
          }
        }
        const mrta::PluginRegistry& plugins = own ? *own : registry();
        mrta::ExperimentOptions options;
        if (!replications.is_none()) {
          options.replications = replications.cast<std::int64_t>();
        }
        options.replications_source = replications.is_none() ? "" : "replications=";
        options.jobs = jobs;
        options.contain_failures = contain_failures;
        options.max_memory = max_memory;
        mrta::RunSettings settings;
        settings.timing = timing;
        settings.progress = progress_printer(progress);
        const mrta::Scenario& s = result->scenario;
        result->result = run_interruptible<mrta::ExperimentResult>(settings.cancel, [&] {
          const mrta::Experiment experiment(s, plugins, options);
          return experiment.run(settings);
        });
        return result;
      },
      py::arg("scenario"), py::arg("allocators"), py::arg("replications"), py::arg("jobs"),
      py::arg("timing"), py::arg("progress"), py::arg("contain_failures"), py::arg("max_memory"),
      py::arg("set"), py::arg("python_allocators"));

  m.def(
      "_sweep",
      [](const std::filesystem::path& scenario, const std::vector<std::string>& vary,
         const std::vector<std::string>& zip, const std::string& where, const py::object& set,
         const py::object& replications, const std::filesystem::path& out, std::size_t jobs,
         bool force, bool timing, bool progress, bool contain_failures, std::uint64_t max_memory) {
        mrta::SweepDefinition definition;
        definition.scenario_file = scenario;
        definition.overrides = overrides_of(set);
        definition.vary = vary;
        definition.zip = zip;
        definition.where = where;
        if (!replications.is_none()) {
          definition.replications = replications.cast<std::int64_t>();
        }
        definition.replications_source = replications.is_none() ? "" : "replications=";
        definition.jobs = jobs;
        definition.contain_failures = contain_failures;
        definition.max_memory = max_memory;
        mrta::SweepSettings settings;
        settings.force = force;
        settings.run.timing = timing;
        settings.run.progress = progress_printer(progress);
        const mrta::SweepOutcome outcome =
            run_interruptible<mrta::SweepOutcome>(settings.run.cancel, [&] {
              const mrta::Campaign campaign(definition, registry());
              settings.out = out.empty() ? campaign.default_directory() : out;
              return campaign.run(settings);
            });
        py::dict d;
        d["out"] = settings.out.string();
        d["ran"] = outcome.ran;
        d["already_done"] = outcome.before.done;
        d["failed"] = outcome.failed;
        d["completed"] = outcome.completed;
        d["seconds"] = outcome.seconds;
        d["stopped_by"] = outcome.stopped_by.empty() ? py::object(py::none())
                                                     : py::object(py::str(outcome.stopped_by));
        d["failures"] = outcome.table_status.failures;
        return d;
      },
      py::arg("scenario"), py::arg("vary"), py::arg("zip"), py::arg("where"), py::arg("set"),
      py::arg("replications"), py::arg("out"), py::arg("jobs"), py::arg("force"), py::arg("timing"),
      py::arg("progress"), py::arg("contain_failures"), py::arg("max_memory"));

  m.def(
      "_claims",
      [](const std::filesystem::path& path, const std::vector<std::string>& vary,
         const std::vector<std::string>& zip, const std::string& where,
         const py::object& replications, const std::filesystem::path& out, std::size_t jobs,
         bool force, bool progress, bool contain_failures, std::uint64_t max_memory) {
        // The settings of `mrtasim claims` (tools/mrtasim/claims_command.cpp),
        // so that the study, and the files it writes, are the tool's.
        mrta::ClaimsSettings settings;
        settings.out = out;
        if (!replications.is_none()) {
          settings.replications = replications.cast<std::int64_t>();
        }
        settings.vary = vary;
        settings.zip = zip;
        settings.where = where;
        settings.force = force;
        settings.jobs = jobs;
        settings.contain_failures = contain_failures;
        settings.max_memory = max_memory;
        mrtasim_python::ClaimsNews news(progress);
        settings.run.progress = news.progress_callback();
        std::optional<mrta::ClaimsFile> file;
        const mrta::ClaimsOutcome outcome =
            run_interruptible<mrta::ClaimsOutcome>(settings.run.cancel, [&] {
              file.emplace(mrta::read_claims_file(path));
              return mrta::run_claims(*file, registry(), settings, &news);
            });
        return mrtasim_python::claims_outcome_dict(*file, outcome, news);
      },
      py::arg("path"), py::arg("vary"), py::arg("zip"), py::arg("where"), py::arg("replications"),
      py::arg("out"), py::arg("jobs"), py::arg("force"), py::arg("progress"),
      py::arg("contain_failures"), py::arg("max_memory"));
}
