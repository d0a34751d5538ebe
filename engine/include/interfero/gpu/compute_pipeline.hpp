#pragma once
// A compute pipeline with one descriptor set whose layout is given explicitly, and the per-frame
// descriptor arena it allocates sets from (reset once per frame, never per dispatch).

#include <vulkan/vulkan.h>

#include <span>

#include <interfero/core/error.hpp>
#include <interfero/gpu/moved.hpp>
#include <vector>

namespace interfero::gpu {

class Context;

enum class BindingKind { SampledImage, StorageImage, UniformBuffer, StorageBuffer };

struct BindingSlot {
  uint32_t binding = 0;
  BindingKind kind = BindingKind::SampledImage;
};

struct BindingValue {
  uint32_t binding = 0;
  BindingKind kind = BindingKind::SampledImage;
  VkImageView view = VK_NULL_HANDLE;
  VkSampler sampler = VK_NULL_HANDLE;
  VkImageLayout layout = VK_IMAGE_LAYOUT_GENERAL;
  VkBuffer buffer = VK_NULL_HANDLE;
  VkDeviceSize offset = 0;
  VkDeviceSize range = VK_WHOLE_SIZE;
};

class DescriptorArena {
 public:
  explicit DescriptorArena(Context& ctx);
  ~DescriptorArena();
  DescriptorArena(const DescriptorArena&) = delete;
  DescriptorArena& operator=(const DescriptorArena&) = delete;
  void reset();
  // A set from the current pool, or from a new one when it is full (pools are made as needed).
  Result<VkDescriptorSet> allocate(VkDescriptorSetLayout layout);

 private:
  VkDevice device_;
  std::vector<VkDescriptorPool> pools_;  // a frame of many passes (bricks) takes more than one
  size_t current_ = 0;
  Result<VkDescriptorPool> make_pool();
};

class ComputePipeline {
 public:
  ComputePipeline() = default;
  // (a driver refusal is an error value; what was made before it is released)
  static Result<ComputePipeline> create(Context& ctx, std::span<const uint32_t> spirv, std::vector<BindingSlot> slots);
  ~ComputePipeline();
  ComputePipeline(ComputePipeline&&) noexcept = default;
  ComputePipeline& operator=(ComputePipeline&& o) noexcept { return replace(*this, std::move(o)); }
  ComputePipeline(const ComputePipeline&) = delete;
  ComputePipeline& operator=(const ComputePipeline&) = delete;
  explicit operator bool() const { return pipeline_ != VK_NULL_HANDLE; }

  // Records the dispatch; an error when no descriptor set could be had (nothing recorded then).
  Status dispatch(VkCommandBuffer cb, DescriptorArena& arena, std::span<const BindingValue> values, uint32_t gx,
                  uint32_t gy, uint32_t gz) const;

 private:
  Moved<VkDevice> device_;
  Moved<VkDescriptorSetLayout> set_layout_;
  Moved<VkPipelineLayout> layout_;
  Moved<VkPipeline> pipeline_;
  std::vector<BindingSlot> slots_;
};

}  // namespace interfero::gpu
