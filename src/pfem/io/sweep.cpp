// Parameter sweeps: expression evaluator, JSON-pointer edits, expansion of a sweep case into plain
// cases, and the runner that executes them as child processes and gathers one table.
#include "pfem/io/sweep.hpp"

#include "pfem/common/text_escape.hpp"
#include "pfem/common/text_file.hpp"
#include "pfem/common/types.hpp"
#include "pfem/io/curve_plot.hpp"
#include "pfem/io/json_reader.hpp"
#include "pfem/io/output_fields.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <sched.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <thread>

extern char** environ;

namespace pfem {

using json_reader::fail;
using json_reader::got;
using json_reader::index;
using json_reader::join;
using json = nlohmann::json;
namespace fs = std::filesystem;

// ---------------------------------------------------------------- expressions

namespace {

// Recursive descent over the grammar
//   expr  := term (('+' | '-') term)*
//   term  := unary (('*' | '/') unary)*
//   unary := ('-' | '+') unary | primary
//   primary := number | name | '(' expr ')'
class ExpressionParser {
 public:
  ExpressionParser(const std::string& text, const std::map<std::string, double>& vars,
                   const std::string& path)
      : s_(text), vars_(vars), path_(path) {}

  double run() {
    skip();
    if (pos_ >= s_.size()) error(pos_, "empty expression");
    const double v = expr();
    skip();
    if (pos_ < s_.size()) error(pos_, fmt::format("unexpected '{}' (an operator is missing?)", s_[pos_]));
    if (!std::isfinite(v)) error(0, "the value is not finite");
    return v;
  }

 private:
  const std::string& s_;
  const std::map<std::string, double>& vars_;
  const std::string& path_;
  std::size_t pos_ = 0;
  int depth_ = 0;

  [[noreturn]] void error(std::size_t at, const std::string& msg) const {
    fail(path_, fmt::format("at position {} of '{}': {}", at + 1, s_, msg));
  }
  void skip() {
    while (pos_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[pos_]))) ++pos_;
  }
  bool eat(char c) {
    skip();
    if (pos_ < s_.size() && s_[pos_] == c) return ++pos_, true;
    return false;
  }

  double expr() {
    double v = term();
    for (;;) {
      if (eat('+')) v += term();
      else if (eat('-')) v -= term();
      else return v;
    }
  }
  double term() {
    double v = unary();
    for (;;) {
      skip();
      const std::size_t op = pos_;
      if (eat('*')) {
        v *= unary();
      } else if (eat('/')) {
        const double d = unary();
        if (d == 0) error(op, "division by zero");
        v /= d;
      } else {
        return v;
      }
    }
  }
  double unary() {
    if (++depth_ > 200) error(pos_, "nested too deeply");
    double v;
    if (eat('-')) v = -unary();
    else if (eat('+')) v = unary();
    else v = primary();
    --depth_;
    return v;
  }
  double primary() {
    skip();
    if (pos_ >= s_.size()) error(pos_, "expected a number, a variable or '(', found the end");
    const char c = s_[pos_];
    if (c == '(') {
      const std::size_t open = pos_++;
      const double v = expr();
      if (!eat(')')) error(pos_, fmt::format("expected ')' to close the '(' at position {}", open + 1));
      return v;
    }
    if (std::isdigit(static_cast<unsigned char>(c)) || c == '.') return number();
    if (std::isalpha(static_cast<unsigned char>(c)) || c == '_') {
      const std::size_t start = pos_;
      while (pos_ < s_.size() &&
             (std::isalnum(static_cast<unsigned char>(s_[pos_])) || s_[pos_] == '_'))
        ++pos_;
      const std::string name = s_.substr(start, pos_ - start);
      const auto it = vars_.find(name);
      if (it == vars_.end()) {
        std::vector<std::string> known;
        for (const auto& [k, v] : vars_) known.push_back(k);
        error(start, fmt::format("unknown variable '{}' (variables: {}){}", name,
                                 known.empty() ? "none" : json_reader::list(known),
                                 json_reader::suggestion(name, known)));
      }
      return it->second;
    }
    error(pos_, fmt::format("unexpected '{}'", c));
  }
  // digits [. digits] [(e|E) [+-] digits], or . digits
  double number() {
    const std::size_t start = pos_;
    auto digits = [&] {
      const std::size_t d0 = pos_;
      while (pos_ < s_.size() && std::isdigit(static_cast<unsigned char>(s_[pos_]))) ++pos_;
      return pos_ - d0;
    };
    std::size_t n = digits();
    if (pos_ < s_.size() && s_[pos_] == '.') ++pos_, n += digits();
    if (n == 0) error(start, "a number needs at least one digit");
    if (pos_ < s_.size() && (s_[pos_] == 'e' || s_[pos_] == 'E')) {
      const std::size_t e = pos_++;
      if (pos_ < s_.size() && (s_[pos_] == '+' || s_[pos_] == '-')) ++pos_;
      if (digits() == 0) error(e, "exponent without digits");
    }
    return std::strtod(s_.substr(start, pos_ - start).c_str(), nullptr);
  }
};

}  // namespace

double evaluate_expression(const std::string& text, const std::map<std::string, double>& variables,
                           const std::string& json_path) {
  return ExpressionParser(text, variables, json_path).run();
}

// ---------------------------------------------------------------- JSON pointers (RFC 6901)

void set_json_pointer(json& doc, const std::string& pointer, json value,
                      const std::string& json_path) {
  if (pointer.empty())
    fail(json_path, "the empty pointer would replace the whole case; point at one value, e.g. "
                    "/time/dt");
  if (pointer[0] != '/')
    fail(json_path, "a JSON pointer starts with '/', e.g. /time/dt, got '" + pointer + "'");
  // Tokens, with ~1 -> '/' and ~0 -> '~' (RFC 6901 §4).
  std::vector<std::string> tokens;
  for (std::size_t i = 1;;) {
    const std::size_t slash = std::min(pointer.find('/', i), pointer.size());
    std::string raw = pointer.substr(i, slash - i), tok;
    for (std::size_t k = 0; k < raw.size(); ++k) {
      if (raw[k] != '~') {
        tok += raw[k];
        continue;
      }
      if (k + 1 < raw.size() && (raw[k + 1] == '0' || raw[k + 1] == '1')) {
        tok += raw[k + 1] == '0' ? '~' : '/';
        ++k;
      } else {
        fail(json_path, "'~' must be followed by 0 or 1 in a JSON pointer (~0 is '~', ~1 is '/')");
      }
    }
    tokens.push_back(tok);
    if (slash == pointer.size()) break;
    i = slash + 1;
  }
  json* cur = &doc;
  std::string where;  // the pointer up to the current value
  auto here = [&] { return where.empty() ? std::string("the case") : "'" + where + "'"; };
  for (std::size_t i = 0; i < tokens.size(); ++i) {
    const std::string& tok = tokens[i];
    const bool last = i + 1 == tokens.size();
    if (cur->is_object()) {
      const auto it = cur->find(tok);
      if (it == cur->end()) {
        // A missing member is added (as an object on the way, e.g. "/newton/max_iterations" in
        // a case without "newton"); a misspelt key is then rejected by the case parser.
        if (last) {
          (*cur)[tok] = std::move(value);
          return;
        }
        cur = &((*cur)[tok] = json::object());
      } else {
        cur = &*it;
      }
    } else if (cur->is_array()) {
      const bool digits = !tok.empty() && std::all_of(tok.begin(), tok.end(), [](char c) {
        return std::isdigit(static_cast<unsigned char>(c));
      });
      if (!digits || (tok.size() > 1 && tok[0] == '0'))
        fail(json_path, fmt::format("'{}' is not an array index ({} is an array of {})", tok,
                                    here(), cur->size()));
      const std::size_t k = tok.size() > 18 ? SIZE_MAX : std::stoull(tok);
      if (k >= cur->size())
        fail(json_path, fmt::format("index {} is out of range: {} has {} element(s)", tok, here(),
                                    cur->size()));
      cur = &(*cur)[k];
    } else {
      fail(json_path, fmt::format("cannot look up '{}' inside {}: it is a {}, not an object or "
                                  "an array", tok, here(), cur->type_name()));
    }
    where += "/";
    for (char c : tok) where += c == '~' ? std::string("~0") : c == '/' ? std::string("~1") : std::string(1, c);
  }
  *cur = std::move(value);
}

// ---------------------------------------------------------------- the sweep section

namespace {

bool is_identifier(const std::string& s) {
  if (s.empty() || !(std::isalpha(static_cast<unsigned char>(s[0])) || s[0] == '_')) return false;
  return std::all_of(s.begin(), s.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_';
  });
}

std::vector<double> as_value_list(const json& v, const std::string& path) {
  if (!v.is_array()) fail(path, "expected an array of numbers, " + got(v));
  if (v.empty()) fail(path, "needs at least one value");
  std::vector<double> out;
  for (std::size_t i = 0; i < v.size(); ++i) out.push_back(json_reader::as_number(v[i], index(path, i)));
  return out;
}

// A `set` value: a number, an expression string, or an array of those.
void check_set_value(const json& v, const std::string& path) {
  if (v.is_number() || v.is_string()) return;
  if (v.is_array()) {
    for (std::size_t i = 0; i < v.size(); ++i) check_set_value(v[i], index(path, i));
    return;
  }
  fail(path, "expected a number, an expression string (e.g. \"25 - Wp/2\") or an array of "
             "those, " + got(v));
}

json evaluate_set_value(const json& v, const std::map<std::string, double>& vars,
                        const std::string& path) {
  if (v.is_number()) return v;
  if (v.is_string()) {
    // Whole numbers are written as integers (so that integer options accept them and messages
    // read "got -1", not "got -1.0").
    const double x = evaluate_expression(v.get<std::string>(), vars, path);
    if (x == std::floor(x) && std::abs(x) < 9007199254740992.0) return json(static_cast<long long>(x));
    return json(x);
  }
  json out = json::array();
  for (std::size_t i = 0; i < v.size(); ++i)
    out.push_back(evaluate_set_value(v[i], vars, index(path, i)));
  return out;
}

std::string values_text(const std::vector<std::pair<std::string, double>>& values) {
  std::string s;
  for (const auto& [name, v] : values) s += fmt::format("{}{} = {}", s.empty() ? "" : ", ", name, v);
  return s;
}

}  // namespace

std::string SweepCase::describe() const { return label + " (" + values_text(values) + ")"; }

bool has_sweep(const json& case_json) {
  return case_json.is_object() && case_json.find("sweep") != case_json.end();
}

SweepSpec parse_sweep(const json& j) {
  json resolved = json::object();
  json_reader::Node n(j, "sweep", resolved);
  SweepSpec s;
  const json* variable = n.find("variable");
  const json* values = n.find("values");
  const json* variables = n.find("variables");
  if (variables) {
    if (variable || values)
      fail(n.at("variables"), "give either \"variable\" with \"values\", or \"variables\", not both");
    if (!variables->is_object() || variables->empty())
      fail(n.at("variables"), "expected an object {\"NAME\": [values...], ...} with at least one "
                              "variable, " + got(*variables));
    for (const auto& item : variables->items()) {
      const std::string path = n.at("variables") + "." + item.key();
      if (!is_identifier(item.key()))
        fail(path, "a variable name is letters, digits and '_', not starting with a digit");
      s.variables.push_back({item.key(), as_value_list(item.value(), path)});
      if (s.variables.back().values.size() != s.variables.front().values.size())
        fail(path, fmt::format("has {} values but '{}' has {}; zipped variables need equal "
                               "lengths", s.variables.back().values.size(),
                               s.variables.front().name, s.variables.front().values.size()));
    }
  } else {
    if (!variable)
      fail("sweep", "required value is missing: \"variable\" (with \"values\"), or \"variables\"");
    const std::string name = json_reader::as_string(*variable, n.at("variable"));
    if (!is_identifier(name))
      fail(n.at("variable"), "a variable name is letters, digits and '_', not starting with a "
                             "digit, got '" + name + "'");
    s.variables.push_back({name, as_value_list(values ? *values : n.need("values"), n.at("values"))});
  }
  s.name = n.text_or("name", s.variables.size() == 1 ? s.variables.front().name : "sweep", false);
  if (!std::all_of(s.name.begin(), s.name.end(), [](char c) {
        return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.';
      }) || s.name.front() == '.')
    fail(n.at("name"), "the name prefixes folder names: use letters, digits, '_', '-' and '.', "
                       "got '" + s.name + "'");
  const json& set = n.need("set");
  if (!set.is_object() || set.empty())
    fail(n.at("set"), "expected an object {\"/json/pointer\": value or \"expression\", ...} with "
                      "at least one entry, " + got(set));
  for (const auto& item : set.items()) {
    check_set_value(item.value(), join(n.at("set"), item.key()));
    s.set.emplace_back(item.key(), item.value());
  }
  n.finish();
  // Distinct cases (their folders are named by the values).
  for (std::size_t a = 0; a < s.size(); ++a)
    for (std::size_t b = 0; b < a; ++b) {
      bool same = true;
      for (const auto& var : s.variables) same = same && var.values[a] == var.values[b];
      if (same)
        fail(variables ? n.at("variables") : n.at("values"),
             fmt::format("case {} repeats the values of case {}", a, b));
    }
  return s;
}

std::vector<SweepCase> select_sweep_cases(const std::vector<SweepCase>& cases,
                                          const std::vector<std::string>& labels) {
  if (labels.empty()) return cases;
  for (const auto& l : labels)
    if (std::none_of(cases.begin(), cases.end(), [&](const SweepCase& c) { return c.label == l; })) {
      std::string known;
      for (const auto& c : cases) known += (known.empty() ? "" : ", ") + c.label;
      throw InputError(fmt::format("--only: '{}' is not a case of the sweep (its cases: {})", l, known));
    }
  std::vector<SweepCase> out;
  for (const auto& c : cases)
    if (std::find(labels.begin(), labels.end(), c.label) != labels.end()) out.push_back(c);
  return out;
}

std::vector<SweepCase> expand_sweep(const json& case_json, const std::string& source_path) {
  if (!has_sweep(case_json)) fail("sweep", "the case has no sweep");
  const SweepSpec spec = parse_sweep(case_json.at("sweep"));
  json base = case_json;
  base.erase("sweep");
  // Relative gmsh paths resolve against the original case file's folder.
  const fs::path folder = fs::path(source_path).parent_path();
  if (auto bodies = base.find("bodies"); bodies != base.end() && bodies->is_array())
    for (json& b : *bodies)
      if (b.is_object() && b.contains("geometry") && b["geometry"].is_object() &&
          b["geometry"].contains("msh") && b["geometry"]["msh"].is_string()) {
        const fs::path p = b["geometry"]["msh"].get<std::string>();
        if (p.is_relative()) b["geometry"]["msh"] = fs::absolute(folder / p).lexically_normal().string();
      }
  std::vector<SweepCase> cases;
  for (std::size_t k = 0; k < spec.size(); ++k) {
    SweepCase c;
    std::map<std::string, double> vars;
    c.label = spec.name;
    for (const auto& var : spec.variables) {
      const double v = var.values[k];
      c.values.emplace_back(var.name, v);
      vars[var.name] = v;
      c.label += spec.variables.size() == 1 ? fmt::format("_{}", v) : fmt::format("_{}{}", var.name, v);
    }
    c.case_json = base;
    for (const auto& [pointer, value] : spec.set) {
      const std::string path = join("sweep.set", pointer);
      try {
        set_json_pointer(c.case_json, pointer, evaluate_set_value(value, vars, path), path);
      } catch (const InputError& e) {
        throw InputError(std::string(e.what()) + " (in case " + c.label + ": " + values_text(c.values) + ")");
      }
    }
    cases.push_back(std::move(c));
  }
  return cases;
}

// ---------------------------------------------------------------- running

int available_cores() {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof set, &set) == 0) return std::max(1, CPU_COUNT(&set));
  return std::max(1u, std::thread::hardware_concurrency());
}

namespace {

using Clock = std::chrono::steady_clock;

std::string read_text(const fs::path& p) {  // "" when missing
  std::string text;
  try_read_text_file(p.string(), text);
  return text;
}

// The last non-empty line of a log (the child's "error: ..." line).
std::string last_line(const std::string& text) {
  std::istringstream is(text);
  std::string line, last;
  while (std::getline(is, line))
    if (!line.empty()) last = line;
  return last;
}

std::string md_cell(const std::string& s) {
  // Numbers with many digits are shortened for reading; the CSV keeps them all.
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (!s.empty() && end && *end == '\0' && std::isfinite(v) && s.size() > 8)
    return fmt::format("{:.6g}", v);
  return markdown_escape(s, false);
}

struct Running {
  pid_t pid;
  std::size_t index;
  Clock::time_point start;
};

// Progress of a sweep: results so far, the children still running and how many are done.
struct SweepState {
  const fs::path& dir;
  const std::vector<SweepCase>& cases;
  const SweepRunOptions& opt;
  std::vector<SweepCaseResult> results;
  std::vector<Running> running;
  std::size_t next = 0, done = 0;
};

// The program the children run; /proc/self/exe is resolved so the logs name the real file.
std::string resolve_executable(const std::string& executable) {
  std::string exe = executable;
  if (exe == "/proc/self/exe") {
    std::error_code ec;
    const fs::path p = fs::read_symlink("/proc/self/exe", ec);
    if (!ec) exe = p.string();
  }
  return exe;
}

// Environment of the children: ours with OMP_NUM_THREADS replaced. envp points into env_text,
// so both must live as long as children are started.
void child_environment(int threads, std::vector<std::string>& env_text, std::vector<char*>& envp) {
  for (char** e = environ; e && *e; ++e)
    if (std::strncmp(*e, "OMP_NUM_THREADS=", 16) != 0) env_text.emplace_back(*e);
  env_text.push_back(fmt::format("OMP_NUM_THREADS={}", threads));
  for (std::string& s : env_text) envp.push_back(s.data());
  envp.push_back(nullptr);
}

// Records the wall time of a finished case and its message (from summary.json, else the last
// line of its log when it did not complete), and reports progress.
void finish_case(SweepState& st, std::size_t k, double wall) {
  SweepCaseResult& r = st.results[k];
  r.wall_time = wall;
  const fs::path cdir = st.dir / st.cases[k].label;
  try {
    const json s = json::parse(read_text(cdir / "summary.json"));
    if (s.contains("message") && s["message"].is_string()) r.message = s["message"];
  } catch (const std::exception&) {
  }
  if (r.message.empty() && r.status != "completed") r.message = last_line(read_text(cdir / "run.log"));
  ++st.done;
  if (st.opt.progress) {
    fmt::print("[{}/{}] {} {} in {:.1f} s{}\n", st.done, st.cases.size(), st.cases[k].describe(),
               r.status, wall, r.status == "completed" ? "" : ": " + r.message);
    std::fflush(stdout);
  }
}

// Starts case k as a child process with stdin from /dev/null and stdout + stderr in its
// run.log. A child that cannot be started counts as done with an internal error.
void start_case(SweepState& st, std::size_t k, const std::string& exe, std::vector<char*>& envp) {
  const SweepCase& c = st.cases[k];
  SweepCaseResult& r = st.results[k];
  r.label = c.label;
  r.values = c.values;
  const fs::path cdir = st.dir / c.label;
  const std::string log = (cdir / "run.log").string();
  const std::string case_file = (cdir / "case.json").string();
  const std::string out = cdir.string();
  std::vector<std::string> args = {exe, "run", case_file, "--out", out, "--no-progress"};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  pid_t pid = -1;
  const int err = posix_spawn(&pid, exe.c_str(), &fa, nullptr, argv.data(), envp.data());
  posix_spawn_file_actions_destroy(&fa);
  if (err != 0) {
    r.status = "internal_error";
    r.message = fmt::format("cannot start {}: {}", exe, std::strerror(err));
    ++st.done;
    if (st.opt.progress) fmt::print("[{}/{}] {} {}: {}\n", st.done, st.cases.size(), c.describe(),
                                    r.status, r.message);
    return;
  }
  if (st.opt.progress) {
    fmt::print("started {} (pid {})\n", c.describe(), pid);
    std::fflush(stdout);
  }
  st.running.push_back({pid, k, Clock::now()});
}

// Collects every child that has exited, without blocking, and sets its status from the exit
// code or signal. Returns whether any was collected.
bool reap_children(SweepState& st) {
  bool reaped = false;
  for (std::size_t i = 0; i < st.running.size();) {
    int status = 0;
    const pid_t got_pid = waitpid(st.running[i].pid, &status, WNOHANG);
    if (got_pid == 0 || (got_pid < 0 && errno == EINTR)) {
      ++i;
      continue;
    }
    const std::size_t k = st.running[i].index;
    SweepCaseResult& r = st.results[k];
    if (got_pid < 0) {
      r.status = "internal_error";
      r.message = std::string("waitpid: ") + std::strerror(errno);
    } else if (WIFEXITED(status)) {
      r.exit_code = WEXITSTATUS(status);
      r.status = r.exit_code == 0   ? "completed"
                 : r.exit_code == 3 ? "failed"
                 : r.exit_code == 2 ? "input_error"
                                    : "internal_error";
    } else {
      r.status = "killed";
      r.exit_code = -1;
      r.message = fmt::format("killed by signal {} ({})", WTERMSIG(status), strsignal(WTERMSIG(status)));
    }
    finish_case(st, k, std::chrono::duration<double>(Clock::now() - st.running[i].start).count());
    st.running.erase(st.running.begin() + static_cast<std::ptrdiff_t>(i));
    reaped = true;
  }
  return reaped;
}

// sweep.json: the sweep's definition, how it was run and the outcome of every case.
json sweep_json(const SweepSpec& spec, const SweepRunOptions& opt,
                const std::vector<SweepCaseResult>& results, int jobs, int threads,
                Clock::time_point t0) {
  json sj;
  sj["name"] = spec.name;
  sj["case"] = opt.source_path;
  sj["variables"] = json::object();
  for (const auto& v : spec.variables) sj["variables"][v.name] = v.values;
  sj["variable_order"] = json::array();
  for (const auto& v : spec.variables) sj["variable_order"].push_back(v.name);
  sj["set"] = json::object();
  for (const auto& [p, v] : spec.set) sj["set"][p] = v;
  sj["jobs"] = jobs;
  sj["threads_per_job"] = threads;
  sj["wall_time_s"] = std::chrono::duration<double>(Clock::now() - t0).count();
  sj["cases"] = json::array();
  for (const auto& r : results) {
    json c;
    c["label"] = r.label;
    c["values"] = json::object();
    for (const auto& [name, v] : r.values) c["values"][name] = v;
    c["status"] = r.status;
    c["exit_code"] = r.exit_code;
    c["wall_s"] = r.wall_time;
    c["message"] = r.message;
    sj["cases"].push_back(c);
  }
  sj["report"] = opt.report;
  return sj;
}

}  // namespace

std::vector<SweepCaseResult> run_sweep(const SweepSpec& spec, const std::vector<SweepCase>& cases,
                                       const SweepRunOptions& opt) {
  const fs::path dir(opt.out_dir);
  fs::create_directories(dir);
  for (const char* f : {"sweep.csv", "sweep.md", "sweep.json"}) fs::remove(dir / f);
  const int cores = available_cores();
  int jobs = opt.jobs > 0 ? opt.jobs : cores;
  jobs = std::max(1, std::min<int>(jobs, static_cast<int>(cases.size())));
  const int threads = std::max(1, cores / jobs);  // jobs x threads <= cores

  const std::string exe = resolve_executable(opt.executable);
  std::vector<std::string> env_text;
  std::vector<char*> envp;
  child_environment(threads, env_text, envp);

  for (const SweepCase& c : cases) {
    fs::create_directories(dir / c.label);
    write_text_atomic((dir / c.label / "case.json").string(), c.case_json.dump(2) + "\n");
  }
  if (opt.progress) {
    fmt::print("sweep {}: {} case(s), {} job(s) at a time x {} thread(s) each ({} core(s)) -> {}\n",
               spec.name, cases.size(), jobs, threads, cores, dir.string());
    std::fflush(stdout);
  }

  SweepState st{dir, cases, opt, std::vector<SweepCaseResult>(cases.size()), {}};
  const auto t0 = Clock::now();
  while (st.next < cases.size() || !st.running.empty()) {
    while (static_cast<int>(st.running.size()) < jobs && st.next < cases.size())
      start_case(st, st.next++, exe, envp);
    const bool reaped = reap_children(st);
    if (!reaped && !st.running.empty()) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }

  write_sweep_table(opt.out_dir, spec, st.results);
  const json sj = sweep_json(spec, opt, st.results, jobs, threads, t0);
  write_text_atomic((dir / "sweep.json").string(), sj.dump(2) + "\n");
  return std::move(st.results);
}

void write_sweep_table(const std::string& out_dir, const SweepSpec& spec,
                       const std::vector<SweepCaseResult>& results) {
  const fs::path dir(out_dir);
  std::vector<std::string> columns = {"case"};
  for (const auto& v : spec.variables) columns.push_back(v.name);
  for (const OutputName& c : kSweepRunColumns) columns.push_back(c.name);
  std::vector<std::map<std::string, std::string>> rows(results.size());
  auto add_column = [&](const std::string& name) {
    if (std::find(columns.begin(), columns.end(), name) == columns.end()) columns.push_back(name);
  };
  // History columns first (last row = final state), then the summary scalars.
  std::vector<json> summaries(results.size());
  for (std::size_t k = 0; k < results.size(); ++k) {
    const SweepCaseResult& r = results[k];
    auto& row = rows[k];
    row["case"] = r.label;
    for (const auto& [name, v] : r.values) row[name] = fmt::format("{}", v);
    row["status"] = r.status;
    row["exit_code"] = std::to_string(r.exit_code);
    row["wall_s"] = fmt::format("{:.3f}", r.wall_time);
    const fs::path cdir = dir / r.label;
    if (fs::exists(cdir / "history.csv")) {
      try {
        const CsvTable t = read_csv_table((cdir / "history.csv").string());
        for (std::size_t c = 0; c < t.columns.size(); ++c) {
          if (std::find(columns.begin(), columns.end(), t.columns[c]) != columns.end() &&
              row.count(t.columns[c]))
            continue;  // never overwrite the fixed columns
          add_column(t.columns[c]);
          if (!t.rows.empty()) row[t.columns[c]] = t.rows.back()[c];
        }
      } catch (const InputError&) {
      }
    }
    try {
      summaries[k] = json::parse(read_text(cdir / "summary.json"));
    } catch (const std::exception&) {
    }
  }
  const std::vector<std::string> fixed_and_history = columns;
  for (std::size_t k = 0; k < results.size(); ++k) {
    if (!summaries[k].is_object()) continue;
    for (const auto& item : summaries[k].items()) {
      const json& v = item.value();
      if (!(v.is_number() || v.is_string() || v.is_boolean())) continue;
      const bool clash = std::find(fixed_and_history.begin(), fixed_and_history.end(),
                                   item.key()) != fixed_and_history.end();
      const std::string name = clash ? "summary_" + item.key() : item.key();
      add_column(name);
      rows[k][name] = v.is_string() ? v.get<std::string>() : v.dump();
    }
  }
  std::string csv;
  for (std::size_t c = 0; c < columns.size(); ++c) csv += (c ? "," : "") + csv_field(columns[c]);
  csv += "\n";
  for (const auto& row : rows) {
    for (std::size_t c = 0; c < columns.size(); ++c) {
      const auto it = row.find(columns[c]);
      csv += (c ? "," : "") + csv_field(it == row.end() ? "" : it->second);
    }
    csv += "\n";
  }
  write_text_atomic((dir / "sweep.csv").string(), csv);

  // sweep.md: the cases, then every other column transposed (one row per quantity).
  auto cell = [&](std::size_t k, const std::string& col) {
    const auto it = rows[k].find(col);
    return it == rows[k].end() ? std::string() : md_cell(it->second);
  };
  std::string md = fmt::format("# Sweep `{}`\n\n{} case(s); variables:", spec.name, results.size());
  for (const auto& v : spec.variables) md += " `" + v.name + "`";
  md += ". Full table: [sweep.csv](sweep.csv). Each case's run folder is linked.\n\n";
  std::vector<std::string> head = {"case"};
  for (const auto& v : spec.variables) head.push_back(v.name);
  for (const OutputName& c : kSweepRunColumns) head.push_back(c.name);
  head.insert(head.end(), {"increments", "cutbacks", "message"});
  md += "|";
  for (const auto& h : head) md += " " + h + " |";
  md += "\n|";
  for (std::size_t i = 0; i < head.size(); ++i) md += "---|";
  md += "\n";
  for (std::size_t k = 0; k < results.size(); ++k) {
    md += "| [" + results[k].label + "](" + results[k].label + "/) |";
    for (std::size_t i = 1; i < head.size(); ++i) md += " " + cell(k, head[i]) + " |";
    md += "\n";
  }
  md += "\n## Final values\n\nLast row of each case's `history.csv`, then the scalars of its "
        "`summary.json`.\n\n| quantity |";
  for (const auto& r : results) md += " " + r.label + " |";
  md += "\n|---|";
  for (std::size_t k = 0; k < results.size(); ++k) md += "---|";
  md += "\n";
  for (const auto& col : columns) {
    if (std::find(head.begin(), head.end(), col) != head.end()) continue;
    md += "| " + md_cell(col) + " |";
    for (std::size_t k = 0; k < results.size(); ++k) md += " " + cell(k, col) + " |";
    md += "\n";
  }
  write_text_atomic((dir / "sweep.md").string(), md);
}

}  // namespace pfem
