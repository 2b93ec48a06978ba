// FormulaField: muparser behind the batched ScalarField interface.
//
// Evaluation strategy. A mu::Parser is not thread-safe (Eval() writes its internal value
// stack), so each evaluating thread gets its own parser, bound once with DefineVar to
// that parser's own x, y, z and parsed once at creation. values() copies each point into
// those three doubles and calls the scalar Eval(), which runs the cached bytecode: no
// parsing, no allocation, no lock.
//
// Why not muparser's bulk mode, Eval(double* results, int n) over arrays bound with
// DefineVar? In muparser 2.3.3 (Debian's libmuparser 2.3.3-0.1) every bulk call starts
// with CreateRPN(), i.e. re-parses the formula and allocates, and, because Debian builds
// it with MUP_USE_OPENMP, opens an OpenMP parallel region and calls omp_set_num_threads()
// on the caller (capping the caller's later parallel regions at 16 threads). Measured for "100*x^2+y^2" on one thread: bulk 500 ns/point for 16
// points per call, 54 ns/point for 256, 11 ns/point from 4096 up; the scalar Eval()
// loop 10.5 ns/point at any batch size. The integrator's batches are one cell's
// quadrature points (tens to hundreds), so the scalar loop wins everywhere.
//
// Thread safety. Parsers live in a pool indexed by omp_get_thread_num() (sized from
// omp_get_max_threads()), but an index alone does not identify a thread: threads of
// nested parallel regions, and threads not started by OpenMP, share index 0. So each
// evaluator carries a busy flag, claimed with one atomic exchange per values() call;
// a thread that finds its preferred evaluator busy takes any idle one or adds a new one
// under the pool's mutex. The table of evaluators is copy-on-grow and old tables are
// kept until destruction, so readers never see freed memory and never lock.
#include "opd/formula_field.h"
#include "opd/math_constants.h"

#include <muParser.h>

#include "opd/batch_formula.h"

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace opd {

namespace {


// Natural logarithm under both names: whatever a muparser version means by "log", ours
// is ln (2.3.3 agrees; older versions documented log as base 10).
double natural_log(double v) { return std::log(v); }
double power(double base, double exponent) { return std::pow(base, exponent); }
// muparser 2.3.3 takes asinh as log(v + sqrt(v^2 + 1)) (13 digits lost beside 0
// and below it), acosh, atanh and log2 by such formulas too: glibc's instead, which
// the batch program (batch_formula.h) calls as well.
double inverse_sinh(double v) { return std::asinh(v); }
double inverse_cosh(double v) { return std::acosh(v); }
double inverse_tanh(double v) { return std::atanh(v); }
double binary_log(double v) { return std::log2(v); }

int current_thread_index() {
#ifdef _OPENMP
  return omp_get_thread_num();
#else
  return 0;
#endif
}

int expected_thread_count() {
#ifdef _OPENMP
  return std::max(1, omp_get_max_threads());
#else
  return 1;
#endif
}

// One parser with its own variables. Aligned to a cache line so that the busy flags and
// variables of different threads do not share one.
struct alignas(64) Evaluator {
  // Throws mu::ParserError if the formula does not parse.
  explicit Evaluator(const std::string& formula) {
    parser.DefineVar("x", &x);
    parser.DefineVar("y", &y);
    parser.DefineVar("z", &z);
    // muparser 2.3.3's own _pi is 3.141592653589, 13 digits only.
    parser.DefineConst("pi", kPi);
    parser.DefineConst("e", kE);
    parser.DefineConst("_pi", kPi);
    parser.DefineConst("_e", kE);
    parser.DefineFun("log", natural_log);
    parser.DefineFun("ln", natural_log);
    parser.DefineFun("pow", power);
    parser.DefineFun("asinh", inverse_sinh);
    parser.DefineFun("acosh", inverse_cosh);
    parser.DefineFun("atanh", inverse_tanh);
    parser.DefineFun("log2", binary_log);
    parser.SetExpr(formula);
    // The first Eval() parses the text into bytecode; later ones only run the bytecode.
    x = 0.5;
    y = 0.25;
    z = 0.125;
    parser.Eval();
  }

  std::atomic<bool> busy{false};
  double x = 0;
  double y = 0;
  double z = 0;
  mu::Parser parser;
};

// The message of a muparser error, in the form
//   formula "x^2+*y": unexpected operator "*" found at position 4
// always naming the position (when muparser knows it) and the token (when there is one).
[[noreturn]] void throw_parse_error(const std::string& formula, const mu::ParserError& error) {
  const int position = error.GetPos();
  std::string token = error.GetToken();
  while (!token.empty() && std::isspace(static_cast<unsigned char>(token.back()))) token.pop_back();
  std::string message;
  if (error.GetCode() == mu::ecUNASSIGNABLE_TOKEN) {
    const bool is_name = !token.empty() && (std::isalpha(static_cast<unsigned char>(token[0])) || token[0] == '_');
    message = std::string(is_name ? "unknown variable or function \"" : "unexpected characters \"") + token +
              "\" at position " + std::to_string(position) +
              " (variables are x, y, z; constants pi, e; functions sin cos tan asin acos atan atan2 sinh "
              "cosh tanh exp log ln log10 log2 sqrt abs sign pow min max)";
  } else {
    message = error.GetMsg();
    while (!message.empty() && (message.back() == '.' || message.back() == '!' || message.back() == ' ')) {
      message.pop_back();
    }
    if (!message.empty()) {
      message[0] = static_cast<char>(std::tolower(static_cast<unsigned char>(message[0])));
    }
    if (position >= 0 && message.find("position") == std::string::npos) {
      message += " at position " + std::to_string(position);
    }
    if (!token.empty() && message.find("\"" + token + "\"") == std::string::npos) {
      message += " (token \"" + token + "\")";
    }
  }
  throw std::invalid_argument("formula \"" + formula + "\": " + message);
}

// muparser's "=" assigns to a variable ("x=1" evaluates to 1 and overwrites x); it has
// no place in a field definition. Comparisons ==, <=, >=, != stay allowed.
void reject_assignment(const std::string& formula) {
  for (std::size_t i = 0; i < formula.size(); ++i) {
    if (formula[i] != '=') continue;
    const char before = i > 0 ? formula[i - 1] : ' ';
    const char after = i + 1 < formula.size() ? formula[i + 1] : ' ';
    if (after == '=') {
      ++i;  // "==": skip its second '='
      continue;
    }
    if (before == '<' || before == '>' || before == '!') continue;
    throw std::invalid_argument("formula \"" + formula + "\": assignment \"=\" at position " +
                                std::to_string(i) + " is not allowed (for equality use \"==\")");
  }
}

}  // namespace

class FormulaField::EvaluatorPool {
 public:
  // Creates the evaluator of slot 0 (parsing the formula; throws mu::ParserError) and
  // room for `slots` threads; the others are created on first use.
  EvaluatorPool(const std::string& formula, int slots) : formula_(formula) {
    std::unique_ptr<Table> table(new Table(std::max(1, slots)));
    evaluators_.push_back(std::make_unique<Evaluator>(formula_));
    table->slots[0].store(evaluators_.back().get(), std::memory_order_relaxed);
    table_.store(table.get(), std::memory_order_release);
    tables_.push_back(std::move(table));
  }

  int result_count() const { return evaluators_.front()->parser.GetNumResults(); }

  // An idle evaluator, marked busy; hand it back with release(). Lock-free unless the
  // calling thread's slot is missing or taken. Throws only std::bad_alloc.
  Evaluator* acquire(int preferred) {
    const Table* table = table_.load(std::memory_order_acquire);
    if (preferred >= 0 && preferred < table->size) {
      Evaluator* evaluator = table->slots[preferred].load(std::memory_order_acquire);
      if (evaluator != nullptr && !evaluator->busy.exchange(true, std::memory_order_acquire)) {
        return evaluator;
      }
    }
    return acquire_slow(preferred);
  }

  static void release(Evaluator* evaluator) {
    evaluator->busy.store(false, std::memory_order_release);
  }

 private:
  // A fixed-size array of evaluator pointers. Published tables are never modified
  // except to fill an empty slot; growth publishes a copy.
  struct Table {
    explicit Table(int n) : size(n), slots(new std::atomic<Evaluator*>[n]) {
      for (int i = 0; i < n; ++i) slots[i].store(nullptr, std::memory_order_relaxed);
    }
    int size;
    std::unique_ptr<std::atomic<Evaluator*>[]> slots;
  };

  Evaluator* acquire_slow(int preferred) {
    std::lock_guard<std::mutex> lock(mutex_);
    Table* table = table_.load(std::memory_order_relaxed);  // only writers, under mutex_
    if (preferred >= table->size) table = grow(preferred + 1);

    // First use by this thread index: create its evaluator.
    if (preferred >= 0 && table->slots[preferred].load(std::memory_order_relaxed) == nullptr) {
      Evaluator* evaluator = create_busy();
      table->slots[preferred].store(evaluator, std::memory_order_release);
      return evaluator;
    }

    // Its evaluator is busy (another thread with the same index): any idle one will do.
    for (int i = 0; i < table->size; ++i) {
      Evaluator* evaluator = table->slots[i].load(std::memory_order_relaxed);
      if (evaluator != nullptr && !evaluator->busy.exchange(true, std::memory_order_acquire)) {
        return evaluator;
      }
    }

    // All busy: add one, in the first empty slot or in a new last slot.
    Evaluator* evaluator = create_busy();
    for (int i = 0; i < table->size; ++i) {
      if (table->slots[i].load(std::memory_order_relaxed) == nullptr) {
        table->slots[i].store(evaluator, std::memory_order_release);
        return evaluator;
      }
    }
    table = grow(table->size + 1);
    table->slots[table->size - 1].store(evaluator, std::memory_order_release);
    return evaluator;
  }

  // Under mutex_. The formula parsed at construction, so this cannot fail to parse.
  Evaluator* create_busy() {
    evaluators_.push_back(std::make_unique<Evaluator>(formula_));
    Evaluator* evaluator = evaluators_.back().get();
    evaluator->busy.store(true, std::memory_order_relaxed);
    return evaluator;
  }

  // Under mutex_. Publishes a copy of the current table with at least `size` slots; the
  // old table stays alive for readers that loaded it.
  Table* grow(int size) {
    const Table* old = table_.load(std::memory_order_relaxed);
    std::unique_ptr<Table> table(new Table(std::max(size, old->size + old->size / 2)));
    for (int i = 0; i < old->size; ++i) {
      table->slots[i].store(old->slots[i].load(std::memory_order_relaxed), std::memory_order_relaxed);
    }
    Table* published = table.get();
    tables_.push_back(std::move(table));
    table_.store(published, std::memory_order_release);
    return published;
  }

  const std::string formula_;
  std::atomic<Table*> table_{nullptr};
  std::mutex mutex_;
  std::vector<std::unique_ptr<Evaluator>> evaluators_;  // owner of every evaluator; mutex_
  std::vector<std::unique_ptr<Table>> tables_;          // every table ever published; mutex_
};

FormulaField::FormulaField(const std::string& formula, Evaluation evaluation) : formula_(formula) {
  reject_assignment(formula);
  try {
    pool_ = std::make_unique<EvaluatorPool>(formula, expected_thread_count());
  } catch (const mu::ParserError& error) {
    throw_parse_error(formula, error);
  }
  if (pool_->result_count() != 1) {
    throw std::invalid_argument("formula \"" + formula + "\": " + std::to_string(pool_->result_count()) +
                                " comma-separated expressions; a field is one expression");
  }
  if (evaluation == Evaluation::kBatches) {
    batch_ = BatchFormula::compile(formula);
    if (batch_ && !batch_agrees()) batch_.reset();
  }
}

bool FormulaField::batch_agrees() const {
  // Points off any grid (no coordinate a short binary fraction, where rounding
  // differences would hide), in 3D and on the plane, and a few large ones.
  constexpr int kCount = 40;
  double x[kCount], y[kCount], z[kCount];
  std::uint64_t state = 0x9E3779B97F4A7C15ull;
  auto uniform = [&state] {  // in [-1.5, 1.5)
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return 3.0 * static_cast<double>(state >> 11) * 0x1.0p-53 - 1.5;
  };
  for (int k = 0; k < kCount; ++k) {
    const double scale = k % 8 == 7 ? 40.0 : 1.0;
    x[k] = scale * uniform();
    y[k] = scale * uniform();
    z[k] = scale * uniform();
  }
  double expected[kCount], got[kCount];
  for (const double* zs : {static_cast<const double*>(z), static_cast<const double*>(nullptr)}) {
    const PointBatch batch{x, y, zs, kCount};
    muparser_values(batch, expected);
    batch_->values(batch, got);
    double scale = 0;
    for (double v : expected)
      if (std::isfinite(v)) scale = std::max(scale, std::abs(v));
    for (int k = 0; k < kCount; ++k) {
      const double a = expected[k], b = got[k];
      const bool agree = std::isnan(a) || std::isnan(b) ? std::isnan(a) && std::isnan(b)
                         : std::isinf(a) || std::isinf(b)
                             ? a == b
                             : std::abs(a - b) <= 1e-12 * std::max(std::abs(a), std::abs(b)) + 1e-14 * scale;
      if (!agree) return false;
    }
  }
  return true;
}

FormulaField::~FormulaField() = default;

void FormulaField::values(const PointBatch& batch, double* out) const {
  if (batch.size <= 0) return;
  if (batch_) return batch_->values(batch, out);
  muparser_values(batch, out);
}

void FormulaField::gradients(const PointBatch& batch, double* out) const {
  if (batch.size <= 0) return;
  if (batch_) return batch_->derivatives(batch, out, nullptr);
  ScalarField::gradients(batch, out);
}

void FormulaField::hessians(const PointBatch& batch, double* out) const {
  if (batch.size <= 0) return;
  if (batch_) return batch_->derivatives(batch, nullptr, out);
  ScalarField::hessians(batch, out);
}

void FormulaField::muparser_values(const PointBatch& batch, double* out) const {
  Evaluator* evaluator = nullptr;
  int k = 0;  // first point not yet written
  try {
    evaluator = pool_->acquire(current_thread_index());
    const mu::Parser& parser = evaluator->parser;
    if (batch.z != nullptr) {
      for (; k < batch.size; ++k) {
        evaluator->x = batch.x[k];
        evaluator->y = batch.y[k];
        evaluator->z = batch.z[k];
        out[k] = parser.Eval();
      }
    } else {
      evaluator->z = 0;
      for (; k < batch.size; ++k) {
        evaluator->x = batch.x[k];
        evaluator->y = batch.y[k];
        out[k] = parser.Eval();
      }
    }
  } catch (...) {
    // Out of memory for a new evaluator, or a muparser internal error: no exception may
    // leave an OpenMP region, so the remaining points become NaN, which the integrator
    // reports.
    for (; k < batch.size; ++k) out[k] = std::numeric_limits<double>::quiet_NaN();
  }
  if (evaluator != nullptr) EvaluatorPool::release(evaluator);
}

}  // namespace opd
