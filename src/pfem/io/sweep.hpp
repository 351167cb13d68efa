// Parameter sweeps declared in one case file (docs/case-file.md, `sweep`): the sweep key is read,
// expanded into one plain case per value (JSON pointers set to numbers or arithmetic expressions
// in the sweep variables), and the cases are run as child processes of the `pfem` binary, in
// parallel; their results are gathered into one table (DIR/sweep.csv, DIR/sweep.md).
#pragma once
#include <nlohmann/json.hpp>

#include <map>
#include <string>
#include <utility>
#include <vector>

namespace pfem {

// ---------------------------------------------------------------- expressions and pointers

// Value of an arithmetic expression: numbers, variables, + - * /, unary minus/plus and
// parentheses, with the usual precedence (* / before + -, left to right). Throws InputError
// "<json_path>: at position P of '<text>': <problem>" (P 1-based) for a syntax error, an unknown
// variable, a division by zero or a non-finite result.
double evaluate_expression(const std::string& text, const std::map<std::string, double>& variables,
                           const std::string& json_path);

// Replaces the value at an RFC 6901 JSON pointer ("/bodies/1/geometry/rectangle/2"; "~1" is '/'
// and "~0" is '~' inside a token). Array indices must exist; a missing object member is added
// (an empty object when the pointer goes on through it). Throws InputError "<json_path>: ..."
// naming the part of the pointer that cannot be followed (index out of range, not an index,
// a number or string in the way).
void set_json_pointer(nlohmann::json& doc, const std::string& pointer, nlohmann::json value,
                      const std::string& json_path);

// ---------------------------------------------------------------- the sweep section

struct SweepVariable {
  std::string name;
  std::vector<double> values;
};

struct SweepSpec {
  std::string name;                     // prefix of the case folders
  std::vector<SweepVariable> variables; // one (`variable` + `values`) or several zipped ones
  // JSON pointer -> number, expression string, or (nested) array of those.
  std::vector<std::pair<std::string, nlohmann::json>> set;
  std::size_t size() const { return variables.empty() ? 0 : variables.front().values.size(); }
};

struct SweepCase {
  std::string label;                                  // folder name, e.g. "punch_width_3"
  std::vector<std::pair<std::string, double>> values; // variable -> value of this case
  nlohmann::json case_json;                           // the case with `sweep` removed, set applied
  std::string describe() const;                       // "punch_width_3 (Wp = 3)"
};

bool has_sweep(const nlohmann::json& case_json);

// Reads and checks the `sweep` object (unknown keys, types, equal lengths, distinct values).
SweepSpec parse_sweep(const nlohmann::json& sweep);

// One case per value: `sweep` removed, every `set` entry evaluated and written. Relative `msh`
// paths of bodies are made absolute (relative to the folder of `source_path`) so that each
// expanded case file also runs from its own folder. Throws InputError.
std::vector<SweepCase> expand_sweep(const nlohmann::json& case_json, const std::string& source_path);

// The cases named in `labels` (folder labels such as "punch_width_20"), in sweep order; all
// cases when `labels` is empty. Throws InputError "--only: ..." listing the sweep's labels for a
// label that names no case.
std::vector<SweepCase> select_sweep_cases(const std::vector<SweepCase>& cases,
                                          const std::vector<std::string>& labels);

// ---------------------------------------------------------------- running

struct SweepRunOptions {
  std::string out_dir;                         // DIR: DIR/<label>/ per case, DIR/sweep.csv
  std::string executable = "/proc/self/exe";   // the pfem binary, run as `EXE run ...`
  int jobs = 0;                                // parallel cases; <= 0: number of cores
  bool progress = true;                        // start/finish lines on stdout
  nlohmann::json report;                       // the case's `report` section, kept in sweep.json
  std::string source_path;                     // the sweep case file, for sweep.json
};

struct SweepCaseResult {
  std::string label;
  std::vector<std::pair<std::string, double>> values;
  std::string status;        // completed | failed | input_error | internal_error | killed
  int exit_code = -1;        // of the child; -1 when killed by a signal
  double wall_time = 0;      // s, measured by the parent
  std::string message;       // summary.json "message" or a note about the exit
};

// Cores this process may run on (sched_getaffinity), at least 1.
int available_cores();

// Writes DIR/<label>/case.json for every case, then runs `EXE run DIR/<label>/case.json --out
// DIR/<label> --no-progress` for each, at most `jobs` at a time (posix_spawn; stdout and stderr
// of each go to DIR/<label>/run.log; OMP_NUM_THREADS = max(1, cores / jobs)). A failing case
// does not stop the others. Then writes DIR/sweep.csv, DIR/sweep.md and DIR/sweep.json.
std::vector<SweepCaseResult> run_sweep(const SweepSpec& spec, const std::vector<SweepCase>& cases,
                                       const SweepRunOptions& options);

// The table of a finished sweep: one row per case with `case`, the variables, `status`,
// `exit_code`, `wall_s`, the last row of the case's history.csv and the scalar keys of its
// summary.json (a key whose name is already a column gets the prefix "summary_").
void write_sweep_table(const std::string& out_dir, const SweepSpec& spec,
                       const std::vector<SweepCaseResult>& results);

}  // namespace pfem
