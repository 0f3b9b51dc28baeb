// The multi-agent environment under mrtasim.env (docs/python.md, "A
// multi-agent environment"): one episode is one run of the scenario with an
// in-process allocator whose decisions are the environment's steps. The run
// goes on a Boost.Context fiber of its own, on the caller's thread: a
// decision suspends it and returns to step(), the next step() resumes it
// with the action. The features, masks and rewards are the dqn plugin's
// (plugins/dqn/dqn_features.hpp, model 6.5).
#ifndef MRTASIM_PYTHON_ENVIRONMENT_HPP
#define MRTASIM_PYTHON_ENVIRONMENT_HPP

#include <pybind11/pybind11.h>

namespace mrtasim_python {

// The class mrtasim._core._Environment.
void bind_environment(pybind11::module_& m);

}  // namespace mrtasim_python

#endif  // MRTASIM_PYTHON_ENVIRONMENT_HPP
