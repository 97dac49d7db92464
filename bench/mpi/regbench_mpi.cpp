// regbench-mpi — `regbench run` with its trials shared among MPI ranks.
//
//   mpirun -n R build/bin/regbench-mpi run SCENARIO [the options of regbench run]
//
// Rank 0 does everything `regbench run` does (checks, run.json, the journal, --resume, the finish
// and the summary) and hands out the jobs one at a time to whichever rank asks next (dynamic load
// balancing: methods differ a hundredfold in cost, so a static split would leave ranks idle). Rank
// 0 also computes jobs itself on --threads local threads, between messages. Every other rank builds
// the same configuration from the same arguments and computes the jobs it is sent. Rows reach the
// journal as they come; the finish puts them in job order, so the output directory is identical to
// a one-process run's apart from the timing columns.
//
// Protocol (all messages to or from rank 0): a worker sends kReady once, then kRows (the job's
// journal rows) after each job; rank 0 answers each with kJob (the job number) or kStop. A worker
// whose job throws sends kError with the message; rank 0 then stops the run (the journal stays for
// --resume) and every worker is sent kStop.
#include <mpi.h>

#include <cstdio>
#include <exception>
#include <iostream>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "../cli/cli.hpp"
#include "regbench/core/error.hpp"
#include "regbench/scenarios/montecarlo.hpp"

namespace {

using regbench::scenarios::JobExecutor;
using regbench::scenarios::JobRows;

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

// Receives one message of any tag from `source` (MPI_ANY_SOURCE allowed).
std::string receive(int source, MPI_Status& status) {
  MPI_Probe(source, MPI_ANY_TAG, MPI_COMM_WORLD, &status);
  int count = 0;
  MPI_Get_count(&status, MPI_CHAR, &count);
  std::string text(static_cast<std::size_t>(count), '\0');
  MPI_Recv(text.data(), count, MPI_CHAR, status.MPI_SOURCE, status.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  return text;
}

void send(int dest, Tag tag, const std::string& text) {
  MPI_Send(text.data(), static_cast<int>(text.size()), MPI_CHAR, dest, tag, MPI_COMM_WORLD);
}

// Rank 0's executor: the pending jobs go, in order, to the next rank that asks, and to rank 0's own
// local threads. Only this (the main) thread calls MPI.
class MpiExecutor final : public JobExecutor {
 public:
  MpiExecutor(int ranks, int local_threads) : stopped_(static_cast<std::size_t>(ranks), false), local_(local_threads) {
    stopped_[0] = true;
  }

  void execute(const std::vector<long>& pending, const std::function<JobRows(long)>& run,
               const std::function<void(const JobRows&)>& sink) override {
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
      receive(static_cast<int>(r), status);  // its kReady, or the rows of a job now discarded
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
          sink(decode(text));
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

// A worker rank: computes the jobs rank 0 sends until told to stop.
void serve_jobs(int argc, char** argv) {
  std::string setup_error;
  std::unique_ptr<regbench::scenarios::JobRunner> runner;
  try {
    runner = std::make_unique<regbench::scenarios::JobRunner>(
        regbench::cli::run_config_from(regbench::cli::parse_run_args(argc, argv)));
  } catch (const std::exception& e) {
    setup_error = e.what();  // rank 0 fails the same way and reports it; wait for its kStop
  }
  send(0, kReady, "");
  for (;;) {
    MPI_Status status;
    const std::string text = receive(0, status);
    if (status.MPI_TAG == kStop) return;
    try {
      if (!runner) throw std::runtime_error(setup_error);
      send(0, kRows, encode((*runner)(std::stol(text))));
    } catch (const std::exception& e) {
      send(0, kError, e.what());
    }
  }
}

int coordinate(int argc, char** argv, int ranks) {
  int status = 0;
  // Rank 0 computes jobs too, on as many local threads as --threads asks (default 1: the other
  // ranks usually fill the other cores).
  const regbench::cli::Args args = regbench::cli::parse_run_args(argc, argv);
  const int local = static_cast<int>(args.integer("--threads", 1, 1, regbench::kMaxThreads));
  MpiExecutor executor(ranks, local);
  try {
    status = regbench::cli::cmd_run_with(argc, argv, &executor);
  } catch (const regbench::InputError& e) {
    std::cerr << "regbench-mpi: " << e.what() << "\n";
    status = 2;
  } catch (const std::exception& e) {
    std::cerr << "regbench-mpi: " << e.what() << "\n";
    status = 1;
  }
  executor.release_workers();
  return status;
}

}  // namespace

int main(int argc, char** argv) {
  int provided = 0;
  MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
  int rank = 0, ranks = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  int status = 0;
  if (argc < 2 || std::string(argv[1]) != "run") {
    if (rank == 0) std::cerr << "usage: mpirun -n R regbench-mpi run SCENARIO [regbench run options]\n";
    status = 2;
  } else if (rank == 0) {
    try {
      status = coordinate(argc, argv, ranks);
    } catch (const regbench::InputError& e) {  // the arguments themselves
      std::cerr << "regbench-mpi: " << e.what() << "\n";
      MpiExecutor(ranks, 0).release_workers();
      status = 2;
    }
  } else {
    serve_jobs(argc, argv);
  }
  // Every rank returns rank 0's status, so that mpirun's exit status is the run's.
  MPI_Bcast(&status, 1, MPI_INT, 0, MPI_COMM_WORLD);
  MPI_Finalize();
  return status;
}
