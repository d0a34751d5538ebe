#include <interfero/gpu/compute_pipeline.hpp>

#include <interfero/gpu/commands.hpp>

#include <interfero/gpu/context.hpp>
#include <interfero/gpu/vk_check.hpp>

namespace interfero::gpu {

namespace {
VkDescriptorType descriptor_type(BindingKind k) {
  switch (k) {
    case BindingKind::SampledImage: return VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER;
    case BindingKind::StorageImage: return VK_DESCRIPTOR_TYPE_STORAGE_IMAGE;
    case BindingKind::UniformBuffer: return VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER;
    case BindingKind::StorageBuffer: return VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
  }
  return VK_DESCRIPTOR_TYPE_MAX_ENUM;
}
}  // namespace

DescriptorArena::DescriptorArena(Context& ctx) : device_(ctx.device()) {}

Result<VkDescriptorPool> DescriptorArena::make_pool() {
  // A pool holds a frame of a few dozen passes; a bricked volume's frame chains more pools.
  VkDescriptorPoolSize sizes[] = {{VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 256},
                                  {VK_DESCRIPTOR_TYPE_STORAGE_IMAGE, 256},
                                  {VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, 128},
                                  {VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 64}};
  VkDescriptorPoolCreateInfo ci{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
  ci.maxSets = 64;
  ci.poolSizeCount = 4;
  ci.pPoolSizes = sizes;
  VkDescriptorPool pool = VK_NULL_HANDLE;
  IFO_VK_TRY(vkCreateDescriptorPool(device_, &ci, nullptr, &pool));
  return pool;
}

DescriptorArena::~DescriptorArena() {
  for (auto p : pools_) vkDestroyDescriptorPool(device_, p, nullptr);
}

void DescriptorArena::reset() {
  // (vkResetDescriptorPool returns VK_SUCCESS and nothing else: the specification has no failure.)
  for (auto p : pools_) vkResetDescriptorPool(device_, p, 0);
  current_ = 0;
}

Result<VkDescriptorSet> DescriptorArena::allocate(VkDescriptorSetLayout layout) {
  for (;;) {
    if (current_ == pools_.size()) {
      IFO_TRY(pool, make_pool());
      pools_.push_back(pool);
    }
    VkDescriptorSetAllocateInfo ai{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO};
    ai.descriptorPool = pools_[current_];
    ai.descriptorSetCount = 1;
    ai.pSetLayouts = &layout;
    VkDescriptorSet set = VK_NULL_HANDLE;
    const VkResult r = vkAllocateDescriptorSets(device_, &ai, &set);
    if (r == VK_SUCCESS) return set;
    if (r != VK_ERROR_OUT_OF_POOL_MEMORY && r != VK_ERROR_FRAGMENTED_POOL) IFO_VK_TRY(r);
    ++current_;
  }
}

Result<ComputePipeline> ComputePipeline::create(Context& ctx, std::span<const uint32_t> spirv,
                                        std::vector<BindingSlot> slots) {
  ComputePipeline p;
  p.device_ = ctx.device();
  p.slots_ = std::move(slots);
  std::vector<VkDescriptorSetLayoutBinding> bindings;
  for (const auto& s : p.slots_) {
    VkDescriptorSetLayoutBinding b{};
    b.binding = s.binding;
    b.descriptorType = descriptor_type(s.kind);
    b.descriptorCount = 1;
    b.stageFlags = VK_SHADER_STAGE_COMPUTE_BIT;
    bindings.push_back(b);
  }
  VkDescriptorSetLayoutCreateInfo lci{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
  lci.bindingCount = static_cast<uint32_t>(bindings.size());
  lci.pBindings = bindings.data();
  IFO_VK_TRY(vkCreateDescriptorSetLayout(p.device_, &lci, nullptr, p.set_layout_.out()));
  VkPipelineLayoutCreateInfo pli{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
  pli.setLayoutCount = 1;
  pli.pSetLayouts = p.set_layout_.out();
  IFO_VK_TRY(vkCreatePipelineLayout(p.device_, &pli, nullptr, p.layout_.out()));

  VkShaderModuleCreateInfo mci{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
  mci.codeSize = spirv.size() * sizeof(uint32_t);
  mci.pCode = spirv.data();
  VkShaderModule module = VK_NULL_HANDLE;
  IFO_VK_TRY(vkCreateShaderModule(p.device_, &mci, nullptr, &module));
  VkComputePipelineCreateInfo ci{VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO};
  ci.stage = {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO};
  ci.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
  ci.stage.module = module;
  ci.stage.pName = "main";
  ci.layout = p.layout_;
  VkResult r = vkCreateComputePipelines(p.device_, VK_NULL_HANDLE, 1, &ci, nullptr, p.pipeline_.out());
  vkDestroyShaderModule(p.device_, module, nullptr);
  IFO_VK_TRY(r);
  return p;
}

ComputePipeline::~ComputePipeline() {
  if (!device_) return;
  if (pipeline_) vkDestroyPipeline(device_, pipeline_, nullptr);
  if (layout_) vkDestroyPipelineLayout(device_, layout_, nullptr);
  if (set_layout_) vkDestroyDescriptorSetLayout(device_, set_layout_, nullptr);
}

Status ComputePipeline::dispatch(VkCommandBuffer cb, DescriptorArena& arena, std::span<const BindingValue> values,
                                 uint32_t gx, uint32_t gy, uint32_t gz) const {
  IFO_TRY(set, arena.allocate(set_layout_));
  std::vector<VkWriteDescriptorSet> writes;
  std::vector<VkDescriptorImageInfo> images(values.size());
  std::vector<VkDescriptorBufferInfo> buffers(values.size());
  for (size_t i = 0; i < values.size(); ++i) {
    const auto& v = values[i];
    VkWriteDescriptorSet w{VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
    w.dstSet = set;
    w.dstBinding = v.binding;
    w.descriptorCount = 1;
    w.descriptorType = descriptor_type(v.kind);
    if (v.kind == BindingKind::UniformBuffer || v.kind == BindingKind::StorageBuffer) {
      buffers[i] = {v.buffer, v.offset, v.range};
      w.pBufferInfo = &buffers[i];
    } else {
      images[i] = {v.sampler, v.view, v.layout};
      w.pImageInfo = &images[i];
    }
    writes.push_back(w);
  }
  vkUpdateDescriptorSets(device_, static_cast<uint32_t>(writes.size()), writes.data(), 0, nullptr);
  vkCmdBindPipeline(cb, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline_);
  vkCmdBindDescriptorSets(cb, VK_PIPELINE_BIND_POINT_COMPUTE, layout_, 0, 1, &set, 0, nullptr);
  count_dispatch();
  vkCmdDispatch(cb, gx, gy, gz);
  return Ok{};
}

}  // namespace interfero::gpu
