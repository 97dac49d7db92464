// regbench-mpi — `regbench run` or `regbench track` with its trials, or `regbench solve --window`
// with its windows, shared among MPI ranks.
//
//   mpirun -n R build/bin/regbench-mpi run SCENARIO [the options of regbench run]
//   mpirun -n R build/bin/regbench-mpi solve --window W [the options of regbench solve]
//   mpirun -n R build/bin/regbench-mpi track SCENARIO --window W [the options of regbench track]
//
// Rank 0 does everything `regbench run` (or `solve`, `track`) does (checks, run.json, the journal,
// --resume, the finish and the summary; for solve the whole-span solve, the fusion and the tests;
// for track the tables' assembly) and hands out the jobs (trials × methods, windows, or a track's
// trials) one at a time to whichever rank asks next
// (dynamic load balancing: methods differ a hundredfold in cost, and windows in their plots, so a
// static split would leave ranks idle). Rank 0 also computes jobs itself on --threads local threads
// (solve, track: one), between messages. Every other rank builds the same configuration from the same
// arguments (solve: reads the same files), when its first job comes, and computes the jobs it is
// sent. A job's result is text (journal rows; a window's record, windowed.hpp); rank 0 puts them in
// job order, so the output is identical to a one-process run's apart from the timing fields.
//
// Protocol (all messages to or from rank 0): a worker sends kReady once, then kRows (the job's
// result) after each job; rank 0 answers each with kJob (the job number) or kStop. A worker whose
// job throws sends kError with the message; rank 0 then stops (a run's journal stays for
// --resume) and every worker is sent kStop.
#include <mpi.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <exception>
#include <functional>
#include <memory>
#include <iostream>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "../cli/cli.hpp"
#include "regbench/core/error.hpp"
#include "regbench/scenarios/experiment/montecarlo.hpp"
#include "regbench/scenarios/solve/windowed.hpp"

namespace {

using regbench::scenarios::JobExecutor;
using regbench::scenarios::JobRows;
using regbench::scenarios::WindowExecutor;

enum Tag : int { kReady = 1, kRows = 2, kError = 3, kJob = 4, kStop = 5 };

std::string encode(const JobRows& rows) {
  return std::to_string(rows.failures) + "\n" + std::to_string(rows.trials.size()) + "\n" + rows.trials +
         rows.trace;
}

JobRows decode(const std::string& text) {
  JobRows rows;
  const std::size_t a = text.find('\n'), b = text.find('\n', a + 1);
  if (a == std::string::npos || b == std::string::npos) throw std::runtime_error("malformed rows message");
  rows.failures = std::stol(text.substr(0, a));
  const std::size_t n = std::stoul(text.substr(a + 1, b - a - 1));
  if (b + 1 + n > text.size()) throw std::runtime_error("truncated rows message");
  rows.trials = text.substr(b + 1, n);
  rows.trace = text.substr(b + 1 + n);
  return rows;
}

// Waiting without spinning. OpenMPI's blocking calls (MPI_Probe, MPI_Recv, MPI_Bcast) poll in a
// busy loop: a rank waiting for its next job, or for rank 0 to finish a whole-span solve of half an
// hour, would burn a core all that time. So every wait here polls (MPI_Iprobe, MPI_Test) and
// sleeps between polls, the sleep doubling from 50 µs to 10 ms: a message waits at most 10 ms to
// be noticed, against jobs of seconds. Only how long a rank waits changes, never what it receives.
class PollingSleep {
 public:
  void operator()() {
    std::this_thread::sleep_for(pause_);
    pause_ = std::min(pause_ * 2, std::chrono::microseconds(10000));
  }

 private:
  std::chrono::microseconds pause_{50};
};

void wait_for(MPI_Request& request) {
  PollingSleep sleep;
  for (int done = 0;;) {
    MPI_Test(&request, &done, MPI_STATUS_IGNORE);
    if (done) return;
    sleep();
  }
}

// Receives one message of any tag from `source` (MPI_ANY_SOURCE allowed).
std::string receive(int source, MPI_Status& status) {
  PollingSleep sleep;
  for (int arrived = 0;;) {
    MPI_Iprobe(source, MPI_ANY_TAG, MPI_COMM_WORLD, &arrived, &status);
    if (arrived) break;
    sleep();
  }
  int count = 0;
  MPI_Get_count(&status, MPI_CHAR, &count);
  std::string text(static_cast<std::size_t>(count), '\0');
  MPI_Recv(text.data(), count, MPI_CHAR, status.MPI_SOURCE, status.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  return text;
}

void send(int dest, Tag tag, const std::string& text) {
  MPI_Send(text.data(), static_cast<int>(text.size()), MPI_CHAR, dest, tag, MPI_COMM_WORLD);
}

// Rank 0's farm: the pending jobs go, in order, to the next rank that asks, and to rank 0's own
// local threads; a job's result is text. Only this (the main) thread calls MPI.
class MpiFarm {
 public:
  MpiFarm(int ranks, int local_threads) : stopped_(static_cast<std::size_t>(ranks), false), local_(local_threads) {
    stopped_[0] = true;
  }

  void execute(const std::vector<long>& pending, const std::function<std::string(long)>& run,
               const std::function<void(const std::string&)>& sink) {
    std::size_t next = 0;
    std::mutex mutex;
    std::exception_ptr failure;
    auto take = [&](long* job) {
      std::lock_guard<std::mutex> lock(mutex);
      if (failure || next >= pending.size()) return false;
      *job = pending[next++];
      return true;
    };
    auto fail = [&](std::exception_ptr e) {
      std::lock_guard<std::mutex> lock(mutex);
      if (!failure) failure = e;
    };
    std::vector<std::thread> locals;
    for (int t = 0; t < local_; ++t)
      locals.emplace_back([&] {
        long job = 0;
        while (take(&job)) try {
            sink(run(job));
          } catch (...) {
            fail(std::current_exception());
          }
      });
    try {
      serve_workers(take, sink);
    } catch (...) {
      fail(std::current_exception());
    }
    for (auto& t : locals) t.join();
    if (failure) std::rethrow_exception(failure);
  }

  // Sends kStop to every worker not yet stopped (after an error, or when rank 0 never executed).
  void release_workers() {
    for (std::size_t r = 1; r < stopped_.size(); ++r) {
      if (stopped_[r]) continue;
      MPI_Status status;
      receive(static_cast<int>(r), status);  // its kReady, or the result of a job now discarded
      send(static_cast<int>(r), kStop, "");
      stopped_[r] = true;
    }
  }

 private:
  template <class Take, class Sink>
  void serve_workers(Take& take, const Sink& sink) {
    std::exception_ptr failure;
    while (running() > 0) {
      MPI_Status status;
      const std::string text = receive(MPI_ANY_SOURCE, status);
      const int worker = status.MPI_SOURCE;
      if (status.MPI_TAG == kRows && !failure) {
        try {
          sink(text);
        } catch (...) {
          failure = std::current_exception();
        }
      } else if (status.MPI_TAG == kError && !failure) {
        failure = std::make_exception_ptr(std::runtime_error("rank " + std::to_string(worker) + ": " + text));
      }
      long job = 0;
      if (!failure && take(&job)) {
        send(worker, kJob, std::to_string(job));
      } else {
        send(worker, kStop, "");
        stopped_[static_cast<std::size_t>(worker)] = true;
      }
    }
    if (failure) std::rethrow_exception(failure);
  }

  int running() const {
    int n = 0;
    for (bool s : stopped_) n += s ? 0 : 1;
    return n;
  }

  std::vector<bool> stopped_;
  int local_;
};

// The farm as a run's executor (journal rows as text) and as the text-job executor of a solve's
// windows or a track's trials.
class MpiJobExecutor final : public JobExecutor {
 public:
  explicit MpiJobExecutor(MpiFarm& farm) : farm_(farm) {}
  void execute(const std::vector<long>& pending, const std::function<JobRows(long)>& run,
               const std::function<void(const JobRows&)>& sink) override {
    farm_.execute(pending, [&](long job) { return encode(run(job)); },
                  [&](const std::string& text) { sink(decode(text)); });
  }

 private:
  MpiFarm& farm_;
};

class MpiWindowExecutor final : public WindowExecutor {
 public:
  explicit MpiWindowExecutor(MpiFarm& farm) : farm_(farm) {}
  void execute(const std::vector<long>& windows, const std::function<std::string(long)>& solve,
               const std::function<void(const std::string&)>& sink) override {
    farm_.execute(windows, solve, sink);
  }

 private:
  MpiFarm& farm_;
};

// What a worker computes: job number → its result as text.
using JobFunction = std::function<std::string(long)>;

// A run's jobs: the journal rows of job j.
JobFunction run_jobs(int argc, char** argv) {
  auto runner = std::make_shared<regbench::scenarios::JobRunner>(
      regbench::cli::run_config_from(regbench::cli::parse_run_args(argc, argv)));
  return [runner](long job) { return encode((*runner)(job)); };
}

// A windowed solve's jobs: the record of window w. The data read without a word (an --asterix
// import's progress and summary): rank 0 has reported them once.
JobFunction solve_windows(int argc, char** argv) {
  auto input = std::make_shared<regbench::cli::SolveInput>(regbench::cli::solve_input(argc, argv, false));
  if (!input->request.windows) throw std::runtime_error("no --window: a solve has no windows to share");
  auto windows = std::make_shared<regbench::scenarios::WindowedSolve>(input->dataset, input->request,
                                                                      *input->request.windows);
  return [input, windows](long w) { return windows->solve(w); };
}

// A track's jobs: the rows of trial j (tracking_run.hpp).
JobFunction track_trials(int argc, char** argv) {
  auto jobs = std::make_shared<regbench::scenarios::TrackingJobs>(
      regbench::cli::tracking_run_from(regbench::cli::parse_track_args(argc, argv)));
  return [jobs](long job) { return (*jobs)(job); };
}

// A worker rank: computes the jobs rank 0 sends until told to stop, setting up (`setup`: reading
// the configuration or the data) when the first job comes, so that a rank sent none reads nothing.
void serve_jobs(const std::function<JobFunction()>& setup) {
  std::string setup_error;
  JobFunction job;
  send(0, kReady, "");
  for (;;) {
    MPI_Status status;
    const std::string text = receive(0, status);
    if (status.MPI_TAG == kStop) return;
    try {
      if (!job && setup_error.empty()) try {
          job = setup();
        } catch (const std::exception& e) {
          setup_error = e.what();  // rank 0 fails the same way and reports it
        }
      if (!job) throw std::runtime_error(setup_error);
      send(0, kRows, job(std::stol(text)));
    } catch (const std::exception& e) {
      send(0, kError, e.what());
    }
  }
}

// Rank 0: the command with its jobs farmed out; 2 for bad input, as the command's own status.
int coordinate(const std::string& command, int argc, char** argv, int ranks) {
  int status = 0;
  // Rank 0 computes jobs too: a run on as many local threads as --threads asks (default 1: the
  // other ranks usually fill the other cores), a solve on one (each window's methods use --threads).
  int local = 1;
  if (command == "run")
    local = static_cast<int>(
        regbench::cli::parse_run_args(argc, argv).integer("--threads", 1, 1, regbench::kMaxThreads));
  MpiFarm farm(ranks, local);
  MpiJobExecutor jobs(farm);
  MpiWindowExecutor windows(farm);
  try {
    status = command == "run"     ? regbench::cli::cmd_run_with(argc, argv, &jobs)
             : command == "track" ? regbench::cli::cmd_track_with(argc, argv, &windows)
                                  : regbench::cli::cmd_solve_with(argc, argv, &windows);
  } catch (const regbench::InputError& e) {
    std::cerr << "regbench-mpi: " << e.what() << "\n";
    status = 2;
  } catch (const std::exception& e) {
    std::cerr << "regbench-mpi: " << e.what() << "\n";
    status = 1;
  }
  farm.release_workers();
  return status;
}

}  // namespace

int main(int argc, char** argv) {
  int provided = 0;
  MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
  regbench::cli::keep_freed_memory_for_reuse();
  int rank = 0, ranks = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  int status = 0;
  const std::string command = argc >= 2 ? argv[1] : "";
  if (command != "run" && command != "solve" && command != "track") {
    if (rank == 0)
      std::cerr << "usage: mpirun -n R regbench-mpi run SCENARIO [regbench run options]\n"
                   "       mpirun -n R regbench-mpi solve --window W [regbench solve options]\n"
                   "       mpirun -n R regbench-mpi track SCENARIO --window W [regbench track options]\n";
    status = 2;
  } else if (rank == 0) {
    try {
      status = coordinate(command, argc, argv, ranks);
    } catch (const regbench::InputError& e) {  // the arguments themselves
      std::cerr << "regbench-mpi: " << e.what() << "\n";
      MpiFarm(ranks, 0).release_workers();
      status = 2;
    }
  } else {
    serve_jobs([&] {
      return command == "run"     ? run_jobs(argc, argv)
             : command == "track" ? track_trials(argc, argv)
                                  : solve_windows(argc, argv);
    });
  }
  // Every rank returns rank 0's status, so that mpirun's exit status is the run's. The workers
  // reach this when their jobs run out, often long before rank 0 does: they wait without spinning.
  MPI_Request request;
  MPI_Ibcast(&status, 1, MPI_INT, 0, MPI_COMM_WORLD, &request);
  wait_for(request);
  MPI_Finalize();
  return status;
}
