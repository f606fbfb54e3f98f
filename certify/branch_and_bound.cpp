// Interval branch and bound: see branch_and_bound.hpp.

#include "certify/branch_and_bound.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <type_traits>

#include "certify/bnb_box.hpp"
#include "exec/executor.hpp"
#include "src/interrupt.hpp"

namespace ftstune {
namespace certify {

const char* to_string(Verdict v) {
  switch (v) {
    case Verdict::certified: return "certified";
    case Verdict::refuted: return "refuted";
    case Verdict::excluded: return "excluded";
    case Verdict::undecided: return "undecided";
  }
  return "?";
}

const char* to_string(CertifyStatus s) {
  switch (s) {
    case CertifyStatus::complete: return "complete";
    case CertifyStatus::limits_reached: return "limits_reached";
    case CertifyStatus::bad_input: return "bad_input";
  }
  return "?";
}

using namespace bnb;

namespace {

/// Empty if the options fit the evaluator, else the rule broken.
std::string check_options(const BoxEvaluator& ev, const CertifyOptions& opt) {
  const int n = ev.dimension();
  std::ostringstream err;
  if (n <= 0 || n > 30) err << "dimension " << n << " not in [1, 30]";
  else if (opt.lower.size() != size_t(n) || opt.upper.size() != size_t(n))
    err << "lower/upper must have " << n << " entries";
  else if (!opt.names.empty() && opt.names.size() != size_t(n))
    err << "names must have " << n << " entries";
  else if (opt.limits.max_depth < 0 || opt.limits.max_depth > 120)
    err << "limits.max_depth must be in [0, 120]";
  else if (opt.use_v_min && !ev.has_V())
    err << "use_v_min needs an evaluator with V";
  else
    for (int j = 0; j < n; ++j)
      if (!(opt.lower[j] <= opt.upper[j]) || !std::isfinite(opt.lower[j]) || !std::isfinite(opt.upper[j]))
        err << "bounds of coordinate " << j << " must be finite with lower <= upper";
  return err.str();
}

/// The breadth-first bisection: each round evaluates the frontier (one task per box, on the
/// executor), splits the boxes that ask for it and keeps the others as leaves; then the tree,
/// the volume fractions and the summary's message.
class Search {
 public:
  using Clock = std::chrono::steady_clock;

  Search(const BoxEvaluator& ev, const CertifyOptions& opt, exec::Executor& executor, CertifySummary& S)
      : opt_(opt), n_(ev.dimension()), runner_(ev, opt), executor_(executor), S_(S), t0_(Clock::now()), frontier_(1) {
    frontier_[0].lo = opt.lower;
    frontier_[0].hi = opt.upper;
  }

  void run() {
    while (!frontier_.empty()) {
      round();
      if (opt_.progress && executor_.is_writer())
        opt_.progress(S_.boxes_evaluated, static_cast<long>(frontier_.size()), seconds());
    }
    write_tree();
    write_leaves_and_fractions();
  }

 private:
  struct Pending {
    Leaf leaf;
    Key key;
    bool has_ce;
    Counterexample ce;
  };
  struct SplitNode {
    Key key;
    int depth, dim;
  };

  double seconds() const { return std::chrono::duration<double>(Clock::now() - t0_).count(); }

  /// Which boxes of the frontier are evaluated: within the box budget, in frontier order
  /// (deterministic); a box that only carries an inherited counterexample needs no evaluation.
  std::vector<char> in_budget() const {
    long budget = std::max(0L, opt_.limits.max_boxes - S_.boxes_evaluated);
    std::vector<char> run_it(frontier_.size(), 0);
    for (std::size_t i = 0; i < frontier_.size(); ++i) {
      const Node& nd = frontier_[i];
      const bool refine = nd.depth < opt_.limits.max_depth && nd.depth < opt_.limits.refine_refuted_depth;
      const bool needs_eval = nd.inherited < 0 || refine;
      if (!needs_eval || budget > 0) {
        run_it[i] = 1;
        if (needs_eval) --budget;
      }
    }
    return run_it;
  }

  /// Every box's outcome, on the executor: one task per box (grouped into chunks by the
  /// executor); every process gets every outcome, in frontier order.
  void evaluate(const std::vector<char>& run_it, std::vector<Outcome>& out, std::vector<char>& skipped) {
    const long nf = static_cast<long>(frontier_.size());
    const exec::SampleFn task = [&](std::uint64_t k) {
      const long i = static_cast<long>(k);
      throw_if_interrupted("certify (branch and bound)");
      const Node& nd = frontier_[i];
      Outcome o;
      int skip = 0;
      if (!run_it[i]) {
        // Over the box budget. A box with an inherited counterexample is still a refuted
        // leaf (its point is known); any other box is undecided.
        skip = 1;
        if (nd.inherited >= 0) {
          o.has_ce = true;
          o.ce = inherited_[nd.inherited];
          o.verdict = Verdict::refuted;
        }
        return encode(o, skip);
      }
      const bool time_up = seconds() > opt_.limits.max_seconds;
      const Counterexample* inh = nd.inherited >= 0 ? &inherited_[nd.inherited] : nullptr;
      o = runner_.run(nd, inh, time_up);
      if (time_up && !o.evaluated && !inh) skip = 2;
      return encode(o, skip);
    };
    const exec::TaskResults tr = exec::map_tasks(executor_, static_cast<std::uint64_t>(nf), task);
    exec::raise_if_failed(tr.exec, "certify (branch and bound)");
    if (tr.records.size() != frontier_.size()) throw std::logic_error("certify: the executor lost outcomes");
    out.assign(frontier_.size(), Outcome{});
    skipped.assign(frontier_.size(), 0);
    for (long i = 0; i < nf; ++i)
      if (!decode(tr.records[i], n_, out[i], skipped[i])) throw std::logic_error("certify: a box outcome did not decode");
  }

  /// The two halves of `nd` along o.split_dim into `next`; a counterexample goes to the half
  /// that holds its point.
  void split(const Node& nd, const Outcome& o, std::vector<Node>& next, std::vector<Counterexample>& next_store) {
    const int j = o.split_dim;
    splits_.push_back({nd.key, nd.depth, j});
    const double m = Interval(nd.lo[j], nd.hi[j]).mid();
    for (int side = 0; side < 2; ++side) {
      Node c;
      c.lo = nd.lo;
      c.hi = nd.hi;
      (side == 0 ? c.hi[j] : c.lo[j]) = m;
      c.depth = nd.depth + 1;
      c.key = child_key(nd.key, nd.depth, side);
      if (o.has_ce) {
        const double pj = o.ce.point[j];
        const bool inside = side == 0 ? pj <= m : pj > m;
        if (inside) {
          c.inherited = static_cast<int>(next_store.size());
          next_store.push_back(o.ce);
        }
      }
      next.push_back(std::move(c));
    }
  }

  /// `nd` is a leaf with outcome o.
  void keep_leaf(const Node& nd, const Outcome& o, char skipped) {
    Pending p;
    p.leaf.lower = nd.lo;
    p.leaf.upper = nd.hi;
    p.leaf.depth = nd.depth;
    p.leaf.evaluated = o.evaluated;
    p.leaf.valid = o.valid;
    p.leaf.g = o.g;
    p.leaf.V = o.V;
    p.leaf.verdict = o.verdict;
    p.leaf.violated_everywhere = o.violated_everywhere;
    p.key = nd.key;
    p.has_ce = o.has_ce;
    if (o.has_ce) p.ce = o.ce;
    if (o.verdict == Verdict::undecided && skipped == 0 && nd.depth >= opt_.limits.max_depth) S_.hit_depth = true;
    done_.push_back(std::move(p));
  }

  /// One round: evaluate the frontier, then split or keep each box.
  void round() {
    std::vector<Outcome> out;
    std::vector<char> skipped;
    evaluate(in_budget(), out, skipped);
    std::vector<Node> next;
    std::vector<Counterexample> next_store;
    for (std::size_t i = 0; i < frontier_.size(); ++i) {
      const Node& nd = frontier_[i];
      const Outcome& o = out[i];
      if (skipped[i] == 1) S_.hit_boxes = true;
      if (skipped[i] == 2) S_.hit_time = true;
      if (o.evaluated) {
        ++S_.boxes_evaluated;
        if (!o.valid) ++S_.invalid_evaluations;
        if (o.inconsistent) ++S_.inconsistent_enclosures;
      }
      S_.max_depth_reached = std::max(S_.max_depth_reached, nd.depth);
      if (o.split) split(nd, o, next, next_store);
      else keep_leaf(nd, o, skipped[i]);
    }
    frontier_ = std::move(next);
    inherited_ = std::move(next_store);
  }

  /// The tree in pre-order: a node's key is its path (left = 0) padded with zeros, so sorting
  /// by (key, depth) puts a node before its left child and the left subtree before the right.
  void write_tree() {
    std::sort(done_.begin(), done_.end(), [](const Pending& a, const Pending& b) { return key_less(a.key, b.key); });
    struct Entry {
      Key key;
      int depth, dim;
    };
    std::vector<Entry> nodes;
    nodes.reserve(done_.size() + splits_.size());
    for (const SplitNode& sn : splits_) nodes.push_back({sn.key, sn.depth, sn.dim});
    for (const Pending& p : done_) nodes.push_back({p.key, p.leaf.depth, -1});
    std::sort(nodes.begin(), nodes.end(), [](const Entry& a, const Entry& b) {
      return key_less(a.key, b.key) || (a.key == b.key && a.depth < b.depth);
    });
    S_.tree.reserve(nodes.size());
    for (const Entry& e : nodes) S_.tree.push_back(e.dim);
  }

  /// The leaves (in tree order) with their counterexamples, the volume fractions, the status
  /// and the message.
  void write_leaves_and_fractions() {
    long double vol[4] = {0, 0, 0, 0}, vol_violated = 0;
    for (Pending& p : done_) {
      long double v = 1;
      for (int j = 0; j < n_; ++j) {
        const double w = opt_.upper[j] - opt_.lower[j];
        if (w > 0) v *= (long double)(p.leaf.upper[j] - p.leaf.lower[j]) / w;
      }
      vol[static_cast<int>(p.leaf.verdict)] += v;
      if (p.leaf.violated_everywhere) vol_violated += v;
      if (p.has_ce) {
        p.ce.leaf = static_cast<int>(S_.leaves.size());
        p.leaf.counterexample = static_cast<int>(S_.counterexamples.size());
        S_.counterexamples.push_back(std::move(p.ce));
      }
      S_.leaves.push_back(std::move(p.leaf));
    }
    const long double total = vol[0] + vol[1] + vol[2] + vol[3];
    S_.fractions.certified = double(vol[0] / total);
    S_.fractions.refuted = double(vol[1] / total);
    S_.fractions.excluded = double(vol[2] / total);
    S_.fractions.undecided = double(vol[3] / total);
    S_.fractions.violated_everywhere = double(vol_violated / total);
    const long double judged = total - vol[2];
    S_.certified_of_judged = judged > 0 ? double(vol[0] / judged) : 0.0;
    S_.seconds = seconds();
    S_.boxes_per_second = S_.seconds > 0 ? S_.boxes_evaluated / S_.seconds : 0.0;
    const bool any_undecided = vol[3] > 0 || S_.hit_boxes || S_.hit_time;
    S_.status = any_undecided ? CertifyStatus::limits_reached : CertifyStatus::complete;
    std::ostringstream msg;
    msg << S_.leaves.size() << " leaves, " << S_.boxes_evaluated << " boxes evaluated";
    if (S_.hit_depth) msg << "; max depth reached";
    if (S_.hit_boxes) msg << "; box limit reached";
    if (S_.hit_time) msg << "; time limit reached (result depends on timing)";
    if (S_.inconsistent_enclosures) msg << "; INCONSISTENT ENCLOSURES: " << S_.inconsistent_enclosures;
    S_.message = msg.str();
  }

  const CertifyOptions& opt_;
  const int n_;
  Runner runner_;
  exec::Executor& executor_;
  CertifySummary& S_;
  const Clock::time_point t0_;
  std::vector<Node> frontier_;
  std::vector<Counterexample> inherited_;  // counterexamples passed to the frontier's boxes
  std::vector<Pending> done_;
  std::vector<SplitNode> splits_;  // the internal nodes of the bisection tree
};

}  // namespace

CertifySummary certify_region(const BoxEvaluator& ev, const CertifyOptions& opt) {
  CertifySummary S;
  S.names = opt.names;
  S.lower = opt.lower;
  S.upper = opt.upper;
  if (std::string why = check_options(ev, opt); !why.empty()) {
    S.message = why;
    return S;
  }
  std::unique_ptr<exec::Executor> own;
  exec::Executor* executor = opt.executor;
  if (!executor) {
    own = std::make_unique<exec::ThreadExecutor>(std::max(1, opt.threads));
    executor = own.get();
  }
  Search(ev, opt, *executor, S).run();
  return S;
}

}  // namespace certify
}  // namespace ftstune
