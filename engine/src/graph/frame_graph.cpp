#include <interfero/graph/frame_graph.hpp>

#include <set>

namespace interfero::graph {

uint64_t hash_bytes(const void* data, size_t size, uint64_t seed) {
  const auto* p = static_cast<const unsigned char*>(data);
  uint64_t h = seed;
  for (size_t i = 0; i < size; ++i) {
    h ^= p[i];
    h *= 1099511628211ull;
  }
  return h;
}

void FrameGraph::begin_frame() {
  passes_.clear();
  order_.clear();
  culled_.clear();
  executed_this_frame_.clear();
}

void FrameGraph::add_pass(PassDesc pass) { passes_.push_back(std::move(pass)); }

void FrameGraph::set_external(const std::string& resource, uint64_t version) {
  external_[resource] = version;
  versions_[resource] = version;
}

Status FrameGraph::compile(const std::vector<std::string>& sinks) {
  std::map<std::string, size_t> producer;
  for (size_t i = 0; i < passes_.size(); ++i)
    for (const auto& out : passes_[i].outputs) {
      if (producer.count(out) || external_.count(out))
        return internal_error(fmt::format("frame graph: resource '{}' has two producers", out));
      producer[out] = i;
    }
  // Depth-first from the sinks: post-order is a valid execution order; a grey node seen again is a cycle.
  std::vector<int> state(passes_.size(), 0);  // 0 unseen, 1 on the stack, 2 done
  std::vector<size_t> ordered;
  std::function<Status(const std::string&, const std::string&)> visit = [&](const std::string& res,
                                                                          const std::string& reader) -> Status {
    if (external_.count(res)) return Ok{};
    auto it = producer.find(res);
    if (it == producer.end())
      return internal_error(fmt::format("frame graph: '{}' reads '{}', which no pass produces", reader, res));
    size_t p = it->second;
    if (state[p] == 2) return Ok{};
    if (state[p] == 1) return internal_error(fmt::format("frame graph: a cycle through pass '{}'", passes_[p].name));
    state[p] = 1;
    for (const auto& in : passes_[p].inputs) IFO_TRY_STATUS(visit(in, passes_[p].name));
    state[p] = 2;
    ordered.push_back(p);
    return Ok{};
  };
  for (const auto& s : sinks) IFO_TRY_STATUS(visit(s, "the output"));
  // What this frame did not declare is forgotten.
  std::set<std::string> declared;
  for (const auto& [res, _] : producer) declared.insert(res);
  for (const auto& p : passes_) declared.insert(p.name);
  std::erase_if(records_, [&](const auto& kv) { return !declared.count(kv.first); });
  std::erase_if(stats_, [&](const auto& kv) { return !declared.count(kv.first); });
  std::erase_if(versions_, [&](const auto& kv) { return !declared.count(kv.first) && !external_.count(kv.first); });
  std::set<size_t> kept(ordered.begin(), ordered.end());
  for (size_t p : ordered) order_.push_back(passes_[p].name);
  for (size_t i = 0; i < passes_.size(); ++i)
    if (!kept.count(i)) {
      culled_.push_back(passes_[i].name);
      stats_[passes_[i].name].culled++;
    }
  // Keep only the surviving passes, in order.
  std::vector<PassDesc> sorted;
  for (size_t p : ordered) sorted.push_back(std::move(passes_[p]));
  passes_ = std::move(sorted);
  return Ok{};
}

Status FrameGraph::execute() {
  // What the frame's passes wrote and read since the last barrier: a hazard is a read after a
  // write (RAW), a write after a write (WAW) or after a read (WAR) of one resource. (A resource has
  // one producer and the order is topological, so only the first occurs within a frame; the others
  // are checked all the same.)
  std::set<std::string> written, read;
  barriers_ = 0;
  for (auto& pass : passes_) {
    Record& rec = records_[pass.name];
    uint64_t token = 0;
    if (pass.bind_outputs) {
      IFO_TRY(bound, pass.bind_outputs());
      token = bound;
    }
    // (A pass may read one resource at two bindings: the record holds each name once.)
    const std::set<std::string> distinct(pass.inputs.begin(), pass.inputs.end());
    bool stale = !rec.valid || rec.param_hash != pass.param_hash || rec.output_token != token ||
                 rec.input_versions.size() != distinct.size();
    for (const auto& in : pass.inputs) {
      auto it = rec.input_versions.find(in);
      if (it == rec.input_versions.end() || it->second != versions_[in]) stale = true;
    }
    for (const auto& out : pass.outputs)
      if (!versions_.count(out)) stale = true;
    if (!stale) {
      stats_[pass.name].cached++;
      continue;
    }
    bool hazard = false;
    for (const auto& in : distinct) hazard = hazard || written.count(in);
    for (const auto& out : pass.outputs) hazard = hazard || written.count(out) || read.count(out);
    if (hazard && barrier_) {
      barrier_();
      ++barriers_;
      written.clear();
      read.clear();
    }
    // (a failure leaves the record as it was: whatever made the pass stale still does next frame)
    IFO_TRY_STATUS(pass.execute());
    read.insert(distinct.begin(), distinct.end());
    written.insert(pass.outputs.begin(), pass.outputs.end());
    stats_[pass.name].executed++;
    executed_this_frame_.push_back(pass.name);
    rec.valid = true;
    rec.param_hash = pass.param_hash;
    rec.output_token = token;
    rec.input_versions.clear();
    for (const auto& in : pass.inputs) rec.input_versions[in] = versions_[in];
    for (const auto& out : pass.outputs) versions_[out] = ++clock_ + (1ull << 40);
  }
  return Ok{};
}

void FrameGraph::invalidate() {
  records_.clear();
  for (auto it = versions_.begin(); it != versions_.end();) {
    if (external_.count(it->first))
      ++it;
    else
      it = versions_.erase(it);
  }
}

PassStats FrameGraph::stats(const std::string& pass) const {
  auto it = stats_.find(pass);
  return it == stats_.end() ? PassStats{} : it->second;
}

std::vector<std::string> FrameGraph::outputs(const std::string& pass) const {
  for (const auto& p : passes_)
    if (p.name == pass) return p.outputs;
  return {};
}

uint64_t FrameGraph::version(const std::string& resource) const {
  auto it = versions_.find(resource);
  return it == versions_.end() ? 0 : it->second;
}

}  // namespace interfero::graph
