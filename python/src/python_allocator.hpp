// Allocators written in Python (docs/python.md, "Allocators in Python"): a
// Python class becomes an in-process policy table (mrta/policy.h) registered
// with mrta::PluginRegistry::add, so that it runs beside the C++ plugins on
// the same traces, through the same host services.
#ifndef MRTASIM_PYTHON_ALLOCATOR_HPP
#define MRTASIM_PYTHON_ALLOCATOR_HPP

#include <mrta/plugins.hpp>

#include <pybind11/pybind11.h>

#include <string>

namespace mrtasim_python {

// The Python types of a turn: Turn, Task, RobotState, Answer, Event, RunInfo,
// and the status, answer and event constants.
void bind_allocator_types(pybind11::module_& m);

// Registers the Python class `cls` with `registry` as the allocator `name`.
// The class needs robot_turn(turn); answer(turn, task, from_robot),
// coordinator_turn(turn), on_event(event), end_cycle(time), save_state(path)
// and load_state(path) are optional. Its `parameters` attribute (a dict of
// name -> default: bool, int, float or str) declares the parameters a
// scenario table may set; an instance is made as cls(info, **parameters).
// Raises TypeError for a class that cannot be one.
void add_python_allocator(mrta::PluginRegistry& registry, const pybind11::object& cls,
                          const std::string& name);

// The interpreter is finalizing (or gone): a thread that takes the GIL now
// is ended by Python, so C++ threads must not try.
bool interpreter_gone();

}  // namespace mrtasim_python

#endif  // MRTASIM_PYTHON_ALLOCATOR_HPP
