#pragma once
// The frame graph: passes declare named inputs and outputs each frame; compile() walks back from
// the sinks (what is shown or written) and culls every pass nothing reads; execute() runs a
// surviving pass only when its parameters or any of its inputs changed since it last ran.
//
// Resources are names. A resource is produced by exactly one pass, or is external (the volume,
// the transfer function), in which case its owner bumps its version when it changes.

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include <interfero/core/error.hpp>

namespace interfero::graph {

struct PassDesc {
  std::string name;
  std::vector<std::string> inputs;
  std::vector<std::string> outputs;
  uint64_t param_hash = 0;  // anything besides the inputs that shapes the outputs
  // Records the pass's work, or says why it cannot (the device refused memory or a descriptor set).
  std::function<Status()> execute;
  // Called for every pass that survives culling, cached or not, before the staleness check: binds
  // the pass's output resources for this frame and returns a token of where they are (the pool's
  // generations, render/resource_pool.hpp), or the error of a resource that could not be made. A
  // changed token makes the pass stale: its outputs now live somewhere its last results were not
  // written.
  std::function<Result<uint64_t>()> bind_outputs;
};

struct PassStats {
  uint64_t executed = 0;  // times the pass ran
  uint64_t cached = 0;    // times it was needed but its outputs were still valid
  uint64_t culled = 0;    // times it was declared but nothing read it
};

class FrameGraph {
 public:
  // Starts declaring a new frame; what passes computed before stays cached.
  void begin_frame();
  void add_pass(PassDesc pass);
  void set_external(const std::string& resource, uint64_t version);
  // Orders the passes that reach `sinks` and culls the rest. Forgets the records, versions and
  // statistics of passes this frame did not declare (and of their outputs), so that names which
  // encode geometry (a lens's rectangle) do not pile up.
  Status compile(const std::vector<std::string>& sinks);
  // Runs the compiled passes that are stale, in dependency order. The first pass that fails stops
  // the frame with its error: its results count as never computed (it runs again next frame), and
  // no pass after it runs.
  Status execute();
  // Forgets every cached result (e.g. after the device images were recreated).
  void invalidate();
  // How execute() orders the passes' reads and writes: `barrier` is called before a pass that reads
  // or writes a resource an earlier pass of the frame wrote, or writes one it read, since the last
  // call (one whole-memory barrier orders everything recorded before it). Passes order their own
  // steps; none records a barrier after itself.
  void set_barrier(std::function<void()> barrier) { barrier_ = std::move(barrier); }
  // Barriers execute() asked for in the last frame.
  uint64_t barriers_last_frame() const { return barriers_; }

  const std::vector<std::string>& order() const { return order_; }
  const std::vector<std::string>& culled() const { return culled_; }
  const std::vector<std::string>& executed_this_frame() const { return executed_this_frame_; }
  PassStats stats(const std::string& pass) const;
  // The outputs a pass of the compiled frame declares (empty when it is not in the frame).
  std::vector<std::string> outputs(const std::string& pass) const;
  uint64_t version(const std::string& resource) const;
  // How many passes and resources the graph keeps state for (bounded by one frame's).
  size_t records() const { return records_.size() + versions_.size() + stats_.size(); }

 private:
  struct Record {
    uint64_t param_hash = 0, output_token = 0;
    std::map<std::string, uint64_t> input_versions;
    bool valid = false;
  };
  std::vector<PassDesc> passes_;
  std::map<std::string, uint64_t> external_;
  std::vector<std::string> order_, culled_, executed_this_frame_;
  std::map<std::string, Record> records_;
  std::map<std::string, uint64_t> versions_;
  std::map<std::string, PassStats> stats_;
  uint64_t clock_ = 0;
  std::function<void()> barrier_;
  uint64_t barriers_ = 0;
};

// FNV-1a over bytes, for parameter hashes.
uint64_t hash_bytes(const void* data, size_t size, uint64_t seed = 1469598103934665603ull);

}  // namespace interfero::graph
