// The whole public API of the mrtasim library (docs/api.md). Link
// mrtasim::mrtasim (find_package(mrtasim)); plugins link mrtasim::policy
// and include mrta/policy.hpp instead.
#ifndef MRTA_MRTASIM_HPP
#define MRTA_MRTASIM_HPP

#include <mrta/claims.hpp>
#include <mrta/engine.hpp>
#include <mrta/error.hpp>
#include <mrta/plugins.hpp>
#include <mrta/results.hpp>
#include <mrta/scenario.hpp>
#include <mrta/sweep.hpp>
#include <mrta/version.hpp>
#include <mrta/writers.hpp>

#endif  // MRTA_MRTASIM_HPP
