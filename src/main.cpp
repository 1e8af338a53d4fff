// granheat command line: run (fresh or --restart), check, batch, info, xdmf, export.
// Exit codes: 0 done, 1 batch with failed runs, 2 bad input (usage errors included) or numerical failure,
// 3 unexpected error, 128 + signal when stopped cleanly by SIGINT / SIGTERM (checkpoint written).
#include <CLI/CLI.hpp>
#include <algorithm>
#include <csignal>
#include <cstdlib>
#include <iostream>
#include <thread>
#include <tuple>

#include "granheat/app/batch.hpp"
#include "granheat/app/export.hpp"
#ifdef GRANHEAT_HAVE_MPI
#include "granheat/app/batch_mpi.hpp"
#endif
#include "granheat/app/info.hpp"
#include "granheat/app/run.hpp"
#include "granheat/core/error.hpp"
#include "granheat/core/parse.hpp"
#include "granheat/io/xdmf_writer.hpp"
#include "granheat/scenario/config.hpp"
#include "granheat/scenario/thermal_lag.hpp"

namespace {

// A command-line usage error (CLI11's ParseError, whose own exit codes are
// 105-114) as one line and exit code 2, like every other bad input.
int usage_error(const CLI::App& app, const CLI::ParseError& e) {
  if (e.get_exit_code() == 0) return app.exit(e);  // --help, --version
  std::string what = e.what();
  std::replace(what.begin(), what.end(), '\n', ' ');
  while (!what.empty() && what.back() == ' ') what.pop_back();
  std::cerr << "granheat: usage error: " << what << " (see granheat --help)\n";
  return 2;
}

// numerics.threads beyond the machine's cores makes a run slower, not faster.
void warn_about_threads(const granheat::Config& config) {
  const unsigned cores = std::thread::hardware_concurrency();
  if (cores > 0 && config.numerics.threads > static_cast<int>(cores))
    std::cerr << "granheat: warning: numerics.threads = " << config.numerics.threads << " is more than the " << cores
              << " cores of this machine: the run will be slower, not faster\n";
}

int granheat_main(int argc, char** argv) {
  CLI::App app{"granheat: thermal DEM of sheared granular materials"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string(GRANHEAT_VERSION));

  std::string config_path, output, restart;
  std::vector<std::string> overrides;
  auto* run = app.add_subcommand("run", "run a simulation from a TOML config");
  auto* run_config = run->add_option("config", config_path, "config file (TOML)");
  auto* run_output = run->add_option("-o,--output", output, "output HDF5 file (overrides output.file)");
  auto* run_set = run->add_option("--set", overrides, "override a config key: section.key=value (TOML value)");
  granheat::RunOptions run_options;
  auto* run_overwrite = run->add_flag("--overwrite", run_options.overwrite,
                                      "replace an existing output (and remove its checkpoint OUT.h5.ckpt.h5)");
  run->add_flag("-q,--quiet", run_options.quiet, "no progress lines");
  run->add_option("--restart", restart,
                  "continue the run stored in this checkpoint (OUT.h5.ckpt.h5) into its output, or into -o")
      ->excludes(run_config)
      ->excludes(run_set)
      ->excludes(run_overwrite);

  auto* check = app.add_subcommand("check", "validate a config without running; print derived parameters");
  check->add_option("config", config_path, "config file (TOML)")->required();
  check->add_option("--set", overrides, "override a config key: section.key=value");

  std::string sweep_path, shard = "0/1";
  granheat::BatchOptions batch_options;
  bool summary_only = false;
  auto* batch = app.add_subcommand("batch",
                                   "run a parameter sweep (one process per run), then summarise it; under "
                                   "`mpirun -np R` (GRANHEAT_MPI builds) the runs are spread over the R ranks");
  batch->add_option("sweep", sweep_path, "sweep file (TOML)")->required();
  std::string jobs = "1";
  batch->add_option("-j,--jobs", jobs,
                    "runs at a time on this machine (1 to " + std::to_string(granheat::kMaxJobs) + ")");
  batch->add_option("--shard", shard, "run only shard i of n (runs r with r mod n == i), e.g. for Slurm arrays");
  auto* resume =
      batch->add_flag("--resume", batch_options.resume, "skip complete runs, continue the others from checkpoints");
  batch->add_flag("--overwrite", batch_options.overwrite, "rerun runs whose outputs exist")->excludes(resume);
  batch->add_flag("--summary-only", summary_only, "only (re)write summary.csv / summary.h5 from the outputs");

  // granheat info OUT.h5: status, parameters, timing, steady-state means.
  std::string info_path, info_from;
  bool info_json = false;
  auto* info = app.add_subcommand("info", "summarise a run's output: status, parameters, steady-state means");
  info->add_option("output", info_path, "output HDF5 file")->required();
  info->add_flag("--json", info_json, "print JSON instead of text");
  info->add_option("--from", info_from, "steady window start strain (default: half of loading.strain)");

  // granheat xdmf OUT.h5: OUT.xdmf for ParaView.
  std::string xdmf_path;
  auto* xdmf = app.add_subcommand("xdmf", "write OUT.xdmf beside an output OUT.h5, for ParaView");
  xdmf->add_option("output", xdmf_path, "output HDF5 file")->required();

  // export: snapshots of an output as LAMMPS files.
  granheat::ExportOptions export_options;
  std::string export_format, export_snapshot;
  auto* export_command = app.add_subcommand("export", "write snapshots of an output as a LAMMPS dump or data file");
  export_command->add_option("output", export_options.input, "granheat output (HDF5)")->required();
  export_command
      ->add_option("--format", export_format, "lammps-dump (OVITO, ParaView) | lammps-data (LAMMPS read_data)")
      ->required();
  auto* export_one = export_command->add_option("--snapshot", export_snapshot, "snapshot number N (default: the last)");
  export_command
      ->add_flag("--all", export_options.all,
                 "every snapshot: a dump of all frames, or a data file each (FILE.NNNNNN.data)")
      ->excludes(export_one);
  export_command->add_option("-o,--output", export_options.output, "file to write (default: OUT.dump / OUT.data)");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return usage_error(app, e);
  }
  try {
    if (*run && restart.empty() && config_path.empty())
      throw granheat::ConfigError("config", "run needs a CONFIG file or --restart CHECKPOINT");
    if (*run && run_output->count() > 0 && output.empty())
      throw granheat::ConfigError("-o", "is empty: name the output file (-o OUT.h5)");
    if (*batch) batch_options.jobs = granheat::parse_integer<int>(jobs, 1, granheat::kMaxJobs, "--jobs");
    if (*run) granheat::install_stop_handlers();
    if (*batch) {
#ifdef GRANHEAT_HAVE_MPI
      // Under mpirun with more than one rank: the runs are spread over the ranks.
      granheat::MpiBatch mpi;
      if (mpi.parallel()) return mpi.batch_main(sweep_path, shard, batch_options, summary_only, std::cerr);
#endif
      const granheat::Sweep sweep = granheat::load_sweep(sweep_path);
      std::tie(batch_options.shard_index, batch_options.shard_count) = granheat::parse_shard(shard);
      // One batch at a time on the sweep's outputs, from the plan to the summary.
      const granheat::io::FileLock lock =
          granheat::lock_batch_output(sweep, batch_options.shard_index, batch_options.shard_count);
      granheat::BatchReport report;
      if (!summary_only) {
        granheat::install_stop_handlers();
        report = granheat::run_batch(sweep, batch_options, std::cerr);
      }
      granheat::write_batch_summary(sweep, std::cerr);
      if (granheat::stop_requested()) return 128 + SIGTERM;
      return report.failed > 0 ? 1 : 0;
    }
    if (*info) {
      double from = -1.0;
      if (!info_from.empty()) {
        char* end = nullptr;
        from = std::strtod(info_from.c_str(), &end);
        if (end == info_from.c_str() || *end != '\0' || !(from >= 0.0))
          throw granheat::ConfigError("--from", "must be a strain >= 0, got '" + info_from + "'");
      }
      const granheat::RunInfo r = granheat::read_run_info(info_path, from);
      if (info_json)
        granheat::print_run_info_json(r, std::cout);
      else
        granheat::print_run_info(r, std::cout);
      return 0;
    }
    if (*xdmf) {
      std::cout << granheat::io::write_xdmf_for(xdmf_path) << "\n";
      return 0;
    }
    if (*export_command) {
      export_options.format = granheat::export_format(export_format);
      if (!export_snapshot.empty())
        export_options.snapshot = granheat::parse_integer<long>(export_snapshot, 0, 999999, "--snapshot");
      granheat::export_snapshots(export_options, std::cerr);
      return 0;
    }
    if (*run && !restart.empty()) {
      const granheat::RunSummary s = granheat::resume_simulation(restart, output, std::cerr, run_options);
      return s.interrupted ? 128 + s.stop_signal : 0;
    }
    granheat::Config config = granheat::load_config(config_path, overrides);
    if (!output.empty()) config.output.file = output;
    warn_about_threads(config);
    if (const std::string lag = granheat::thermal_lag_warning(config); !lag.empty())
      std::cerr << "granheat: warning: " << lag << "\n";
    if (*check) {
      std::cout << granheat::config_to_toml(config) << "\n# derived\n";
      std::cout << granheat::describe(config);
      std::cout << "config OK\n";
      return 0;
    }
    run_options.inputs = {config_path};
    const granheat::RunSummary s = granheat::run_simulation(config, std::cerr, run_options);
    return s.interrupted ? 128 + s.stop_signal : 0;
  } catch (const granheat::Error& e) {
    std::cerr << "granheat: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "granheat: unexpected error: " << e.what() << "\n";
    return 3;
  }
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return granheat_main(argc, argv);
  } catch (...) {  // e.g. std::bad_alloc while setting up the command line
    std::cerr << "granheat: unexpected error\n";
    return 3;
  }
}
