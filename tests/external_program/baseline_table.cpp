// Runs the published baseline with two allocators and three replications,
// checks that every task is accounted for, prints the table and writes the
// result files: the example of docs/api.md.
//
// usage: baseline_table SCENARIO_FILE OUT_DIR
#include <mrta/mrtasim.hpp>

#include <filesystem>
#include <iostream>

int main(int argc, char** argv) {
  if (argc != 3) {
    std::cerr << "usage: baseline_table SCENARIO_FILE OUT_DIR\n";
    return 2;
  }
  try {
    // Plugins from the installed plugin folder and MRTASIM_PLUGIN_PATH.
    const mrta::PluginRegistry plugins;
    // The scenario, with overrides in the --set grammar of the tool; the
    // registry tells the tables of allocators it no longer lists.
    const mrta::Scenario scenario = mrta::load_scenario(
        argv[1], mrta::scenario_options(plugins, {"allocators=[\"local\", \"auction\"]"}));
    mrta::ExperimentOptions experiment_options;
    experiment_options.replications = 3;
    const mrta::Experiment experiment(scenario, plugins, experiment_options);

    mrta::RunSettings settings;
    settings.timing = false;  // every output byte-identical for a seed
    settings.progress = [](const mrta::ProgressUpdate& update) {
      std::cerr << update.done << "/" << update.total << " " << update.what << "\n";
    };
    const mrta::ExperimentResult result = experiment.run(settings);

    // Conservation (model section 8): each task that arrived completed,
    // failed or is still pending at the end.
    for (const auto& replication : result.runs) {
      for (const auto& run : replication) {
        if (!run) {
          continue;  // a failed run; see result.failures
        }
        const mrta::Summary& s = run->summary;
        if (s.arrived != s.completed + s.failed + s.pending_at_end) {
          std::cerr << run->name << ": tasks are lost\n";
          return 1;
        }
      }
    }
    for (const mrta::RunFailure& failure : result.failures) {
      std::cerr << result.describe(failure) << "\n";
    }

    std::cout << mrta::results_table(scenario, result);
    const mrta::Aggregates aggregates = result.aggregates();
    const std::size_t completed = *mrta::metric_index("completed_window");
    for (std::size_t a = 0; a < aggregates.allocators.size(); ++a) {
      if (const auto& e = aggregates.estimates[a][completed]) {
        std::cout << aggregates.allocators[a] << ": " << e->mean
                  << " completed in the window, 95% CI [" << e->ci95_low << ", " << e->ci95_high
                  << "]\n";
      }
    }

    std::filesystem::create_directories(argv[2]);
    mrta::write_files(argv[2], mrta::result_files(scenario, result));
    return result.failures.empty() ? 0 : 1;
  } catch (const mrta::Error& error) {
    std::cerr << error.what() << " (" << mrta::error_code_name(error.code()) << ")\n";
    return error.code() == mrta::ErrorCode::BadInput ? 2 : 1;
  }
}
