#include <interfero/gpu/context.hpp>

#include <interfero/gpu/vk_check.hpp>

#include <spdlog/spdlog.h>

#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>

#include <dlfcn.h>
#include <link.h>

namespace interfero::gpu {

namespace {
#if defined(__SANITIZE_ADDRESS__)
// Sanitizer builds only: the Vulkan loader unloads the driver and the layers when the instance
// goes, and LeakSanitizer then reports what they keep for the process's life with frames of an
// unknown module, which no suppression can name. Pinning them (RTLD_NODELETE on what is loaded
// already) keeps their names for tests/lsan.supp.
void pin_vulkan_libraries() {
  dl_iterate_phdr(
      [](dl_phdr_info* info, size_t, void*) {
        const char* name = info->dlpi_name;
        if (name && (std::strstr(name, "libvulkan_") || std::strstr(name, "libVkLayer_")))
          dlopen(name, RTLD_NOW | RTLD_NOLOAD | RTLD_NODELETE);  // (a handle never closed: that is the point)
        return 0;
      },
      nullptr);
}
#else
void pin_vulkan_libraries() {}
#endif
}  // namespace

const char* vk_result_name(VkResult r) {
  switch (r) {
    case VK_SUCCESS: return "VK_SUCCESS";
    case VK_ERROR_OUT_OF_HOST_MEMORY: return "VK_ERROR_OUT_OF_HOST_MEMORY";
    case VK_ERROR_OUT_OF_DEVICE_MEMORY: return "VK_ERROR_OUT_OF_DEVICE_MEMORY";
    case VK_ERROR_INITIALIZATION_FAILED: return "VK_ERROR_INITIALIZATION_FAILED";
    case VK_ERROR_DEVICE_LOST: return "VK_ERROR_DEVICE_LOST";
    case VK_ERROR_LAYER_NOT_PRESENT: return "VK_ERROR_LAYER_NOT_PRESENT";
    case VK_ERROR_EXTENSION_NOT_PRESENT: return "VK_ERROR_EXTENSION_NOT_PRESENT";
    case VK_ERROR_FEATURE_NOT_PRESENT: return "VK_ERROR_FEATURE_NOT_PRESENT";
    case VK_ERROR_INCOMPATIBLE_DRIVER: return "VK_ERROR_INCOMPATIBLE_DRIVER";
    case VK_ERROR_FORMAT_NOT_SUPPORTED: return "VK_ERROR_FORMAT_NOT_SUPPORTED";
    case VK_TIMEOUT: return "VK_TIMEOUT";
    default: return "VkResult(other)";
  }
}

namespace {

constexpr const char* kValidationLayer = "VK_LAYER_KHRONOS_validation";

bool has_layer(const char* name) {
  uint32_t n = 0;
  vkEnumerateInstanceLayerProperties(&n, nullptr);
  std::vector<VkLayerProperties> layers(n);
  vkEnumerateInstanceLayerProperties(&n, layers.data());
  return std::any_of(layers.begin(), layers.end(),
                     [&](const VkLayerProperties& l) { return std::strcmp(l.layerName, name) == 0; });
}

// Lower is preferred: a discrete GPU first, then integrated, then virtual, then a CPU device (lavapipe).
int type_rank(VkPhysicalDeviceType t) {
  switch (t) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return 0;
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return 1;
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return 2;
    case VK_PHYSICAL_DEVICE_TYPE_CPU: return 3;
    default: return 4;
  }
}

const char* type_name(VkPhysicalDeviceType t) {
  switch (t) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return "discrete";
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return "integrated";
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return "virtual";
    case VK_PHYSICAL_DEVICE_TYPE_CPU: return "cpu";
    default: return "other";
  }
}

VkInstance make_bare_instance() {
  VkApplicationInfo app{VK_STRUCTURE_TYPE_APPLICATION_INFO};
  app.pApplicationName = "interfero";
  app.apiVersion = VK_API_VERSION_1_3;
  VkInstanceCreateInfo ci{VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO};
  ci.pApplicationInfo = &app;
  VkInstance inst = VK_NULL_HANDLE;
  if (vkCreateInstance(&ci, nullptr, &inst) != VK_SUCCESS) return VK_NULL_HANDLE;
  return inst;
}

}  // namespace

std::vector<std::string> Context::list_devices() {
  std::vector<std::string> out;
  VkInstance inst = make_bare_instance();
  if (!inst) return out;
  uint32_t n = 0;
  vkEnumeratePhysicalDevices(inst, &n, nullptr);
  std::vector<VkPhysicalDevice> devs(n);
  vkEnumeratePhysicalDevices(inst, &n, devs.data());
  for (auto d : devs) {
    VkPhysicalDeviceProperties p;
    vkGetPhysicalDeviceProperties(d, &p);
    out.push_back(fmt::format("{} ({})", p.deviceName, type_name(p.deviceType)));
  }
  vkDestroyInstance(inst, nullptr);
  return out;
}

VKAPI_ATTR VkBool32 VKAPI_CALL Context::debug_callback(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                                       VkDebugUtilsMessageTypeFlagsEXT /*types*/,
                                                       const VkDebugUtilsMessengerCallbackDataEXT* data,
                                                       void* user) {
  auto* self = static_cast<Context*>(user);
  if (severity >= VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT) {
    std::string msg = data && data->pMessage ? data->pMessage : "(no message)";
    spdlog::error("vulkan validation: {}", msg);
    std::lock_guard lock(self->messages_mutex_);
    self->messages_.push_back(std::move(msg));
  }
  return VK_FALSE;
}

namespace {

// The instance (with the validation layer, its messenger and, asked by INTERFERO_SYNC_VALIDATION=1,
// its synchronisation validation) that `callback` hears the layer through.
Status create_instance(const ContextOptions& options, PFN_vkDebugUtilsMessengerCallbackEXT callback, void* user_data,
                       VkInstance& instance, VkDebugUtilsMessengerEXT& messenger) {
  VkApplicationInfo app{VK_STRUCTURE_TYPE_APPLICATION_INFO};
  app.pApplicationName = "interfero";
  app.applicationVersion = VK_MAKE_VERSION(0, 1, 0);
  app.pEngineName = "interfero";
  app.apiVersion = VK_API_VERSION_1_3;

  std::vector<const char*> layers;
  std::vector<const char*> extensions;
  if (options.validation) {
    layers.push_back(kValidationLayer);
    extensions.push_back(VK_EXT_DEBUG_UTILS_EXTENSION_NAME);
  }
  for (const auto& e : options.instance_extensions) extensions.push_back(e.c_str());

  VkDebugUtilsMessengerCreateInfoEXT dbg{VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT};
  dbg.messageSeverity = VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
  dbg.messageType = VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT |
                    VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT;
  dbg.pfnUserCallback = callback;
  dbg.pUserData = user_data;

  VkInstanceCreateInfo ici{VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO};
  ici.pApplicationInfo = &app;
  ici.enabledLayerCount = static_cast<uint32_t>(layers.size());
  ici.ppEnabledLayerNames = layers.data();
  ici.enabledExtensionCount = static_cast<uint32_t>(extensions.size());
  ici.ppEnabledExtensionNames = extensions.data();
  if (options.validation) ici.pNext = &dbg;
  // The layer's synchronisation validation (hazards between commands that no barrier orders), on
  // with INTERFERO_SYNC_VALIDATION=1: `./interfero test --quick` runs its tests under it; it slows a
  // frame several-fold, too much for the whole suite.
  const VkValidationFeatureEnableEXT sync_check = VK_VALIDATION_FEATURE_ENABLE_SYNCHRONIZATION_VALIDATION_EXT;
  VkValidationFeaturesEXT features{VK_STRUCTURE_TYPE_VALIDATION_FEATURES_EXT};
  features.enabledValidationFeatureCount = 1;
  features.pEnabledValidationFeatures = &sync_check;
  const char* sync_env = std::getenv("INTERFERO_SYNC_VALIDATION");
  const bool sync = options.validation && sync_env && std::string(sync_env) == "1";
  if (sync) {
    extensions.push_back(VK_EXT_VALIDATION_FEATURES_EXTENSION_NAME);
    ici.enabledExtensionCount = static_cast<uint32_t>(extensions.size());
    ici.ppEnabledExtensionNames = extensions.data();
    features.pNext = &dbg;
    ici.pNext = &features;
  }
  if (VkResult r = vkCreateInstance(&ici, nullptr, &instance); r != VK_SUCCESS)
    return internal_error(fmt::format("cannot create a Vulkan instance ({}); is a Vulkan driver installed "
                                      "(Debian package mesa-vulkan-drivers)?",
                                      vk_result_name(r)));

  if (options.validation) {
    auto fn = reinterpret_cast<PFN_vkCreateDebugUtilsMessengerEXT>(
        vkGetInstanceProcAddr(instance, "vkCreateDebugUtilsMessengerEXT"));
    if (!fn || fn(instance, &dbg, nullptr, &messenger) != VK_SUCCESS)
      return internal_error("cannot create the Vulkan debug messenger");
  }
  return Ok{};
}

}  // namespace

Result<std::unique_ptr<Context>> Context::create(const ContextOptions& options) {
  std::unique_ptr<Context> ctx(new Context());
  ctx->validation_ = options.validation;

  if (options.validation && !has_layer(kValidationLayer))
    return internal_error(
        "the Khronos validation layer is not installed (Debian package vulkan-validationlayers)");

  IFO_TRY_STATUS(create_instance(options, &Context::debug_callback, ctx.get(), ctx->instance_, ctx->messenger_));

  if (options.make_surface) {
    ctx->surface_ = options.make_surface(ctx->instance_);
    if (!ctx->surface_) return internal_error("cannot create a Vulkan surface for the window");
  }

  uint32_t n = 0;
  vkEnumeratePhysicalDevices(ctx->instance_, &n, nullptr);
  std::vector<VkPhysicalDevice> devs(n);
  vkEnumeratePhysicalDevices(ctx->instance_, &n, devs.data());
  if (devs.empty()) return internal_error("no Vulkan device found (install mesa-vulkan-drivers for lavapipe)");

  struct Candidate {
    VkPhysicalDevice dev;
    VkPhysicalDeviceProperties props;
    uint32_t family;
  };
  std::vector<Candidate> candidates;
  std::vector<std::string> names;
  for (auto d : devs) {
    VkPhysicalDeviceProperties p;
    vkGetPhysicalDeviceProperties(d, &p);
    names.push_back(p.deviceName);
    if (p.apiVersion < VK_API_VERSION_1_2) continue;
    uint32_t qn = 0;
    vkGetPhysicalDeviceQueueFamilyProperties(d, &qn, nullptr);
    std::vector<VkQueueFamilyProperties> qs(qn);
    vkGetPhysicalDeviceQueueFamilyProperties(d, &qn, qs.data());
    for (uint32_t i = 0; i < qn; ++i) {
      if (!(qs[i].queueFlags & VK_QUEUE_COMPUTE_BIT)) continue;
      if (ctx->surface_) {
        VkBool32 present = VK_FALSE;
        vkGetPhysicalDeviceSurfaceSupportKHR(d, i, ctx->surface_, &present);
        if (!present || !(qs[i].queueFlags & VK_QUEUE_GRAPHICS_BIT)) continue;
      }
      candidates.push_back({d, p, i});
      break;
    }
  }
  if (!options.device_name.empty()) {
    std::erase_if(candidates, [&](const Candidate& c) {
      return std::string(c.props.deviceName).find(options.device_name) == std::string::npos;
    });
    if (candidates.empty())
      return input_error(fmt::format("no Vulkan device matches --device '{}' (available: {})",
                                     options.device_name, fmt::join(names, ", ")));
  }
  if (candidates.empty()) return internal_error("no Vulkan 1.2 device with a compute queue");
  std::stable_sort(candidates.begin(), candidates.end(), [](const Candidate& a, const Candidate& b) {
    return type_rank(a.props.deviceType) < type_rank(b.props.deviceType);
  });
  const Candidate& pick = candidates.front();
  ctx->physical_ = pick.dev;
  ctx->queue_family_ = pick.family;
  ctx->device_name_ = pick.props.deviceName;
  ctx->timestamp_period_ns_ = pick.props.limits.timestampPeriod;
  ctx->cpu_device_ = pick.props.deviceType == VK_PHYSICAL_DEVICE_TYPE_CPU;
  ctx->limits_.max_image_dimension_2d = pick.props.limits.maxImageDimension2D;
  ctx->limits_.max_image_dimension_3d = pick.props.limits.maxImageDimension3D;
  ctx->limits_.min_uniform_offset_alignment = pick.props.limits.minUniformBufferOffsetAlignment;
  vkGetPhysicalDeviceMemoryProperties(pick.dev, &ctx->memory_props_);
  for (uint32_t i = 0; i < ctx->memory_props_.memoryHeapCount; ++i)
    ctx->limits_.largest_heap = std::max<uint64_t>(ctx->limits_.largest_heap, ctx->memory_props_.memoryHeaps[i].size);
  VkPhysicalDeviceMaintenance3Properties m3{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_MAINTENANCE_3_PROPERTIES};
  VkPhysicalDeviceProperties2 p2{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2};
  p2.pNext = &m3;
  vkGetPhysicalDeviceProperties2(pick.dev, &p2);
  ctx->limits_.max_memory_allocation = m3.maxMemoryAllocationSize;
  spdlog::debug("Vulkan device: {} ({})", ctx->device_name_, type_name(pick.props.deviceType));

  float priority = 1.0f;
  VkDeviceQueueCreateInfo qci{VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO};
  qci.queueFamilyIndex = pick.family;
  qci.queueCount = 1;
  qci.pQueuePriorities = &priority;
  VkPhysicalDeviceFeatures supported{};
  vkGetPhysicalDeviceFeatures(pick.dev, &supported);
  VkPhysicalDeviceFeatures enabled{};
  enabled.shaderFloat64 = supported.shaderFloat64;
  ctx->float64_ = supported.shaderFloat64 == VK_TRUE;
  VkDeviceCreateInfo dci{VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO};
  std::vector<const char*> device_ext;
  if (ctx->surface_) device_ext.push_back(VK_KHR_SWAPCHAIN_EXTENSION_NAME);
  // Host memory import, on CPU devices (see imports_host_memory).
  bool import_host = false;
  if (pick.props.deviceType == VK_PHYSICAL_DEVICE_TYPE_CPU && !std::getenv("INTERFERO_NO_HOST_IMPORT")) {
    uint32_t n_ext = 0;
    vkEnumerateDeviceExtensionProperties(pick.dev, nullptr, &n_ext, nullptr);
    std::vector<VkExtensionProperties> exts(n_ext);
    vkEnumerateDeviceExtensionProperties(pick.dev, nullptr, &n_ext, exts.data());
    VkPhysicalDeviceExternalMemoryHostPropertiesEXT hp{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_EXTERNAL_MEMORY_HOST_PROPERTIES_EXT};
    VkPhysicalDeviceProperties2 hp2{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2};
    hp2.pNext = &hp;
    for (const auto& e : exts)
      if (std::string(e.extensionName) == VK_EXT_EXTERNAL_MEMORY_HOST_EXTENSION_NAME) {
        vkGetPhysicalDeviceProperties2(pick.dev, &hp2);
        // (the engine's mappings are aligned to 2 MiB)
        import_host = hp.minImportedHostPointerAlignment <= (VkDeviceSize(2) << 20);
        ctx->host_import_alignment_ = hp.minImportedHostPointerAlignment;
      }
    if (import_host) device_ext.push_back(VK_EXT_EXTERNAL_MEMORY_HOST_EXTENSION_NAME);
  }
  {
    // What memory the device can still give (memory_budget): the driver knows other processes'.
    uint32_t n_ext = 0;
    vkEnumerateDeviceExtensionProperties(pick.dev, nullptr, &n_ext, nullptr);
    std::vector<VkExtensionProperties> exts(n_ext);
    vkEnumerateDeviceExtensionProperties(pick.dev, nullptr, &n_ext, exts.data());
    for (const auto& e : exts)
      if (std::string(e.extensionName) == VK_EXT_MEMORY_BUDGET_EXTENSION_NAME) ctx->memory_budget_ext_ = true;
    if (ctx->memory_budget_ext_) device_ext.push_back(VK_EXT_MEMORY_BUDGET_EXTENSION_NAME);
  }
  dci.enabledExtensionCount = uint32_t(device_ext.size());
  dci.ppEnabledExtensionNames = device_ext.data();
  dci.queueCreateInfoCount = 1;
  dci.pQueueCreateInfos = &qci;
  dci.pEnabledFeatures = &enabled;
  if (VkResult r = vkCreateDevice(pick.dev, &dci, nullptr, &ctx->device_); r != VK_SUCCESS)
    return internal_error(fmt::format("cannot create the Vulkan device on {} ({})", ctx->device_name_, vk_result_name(r)));
  vkGetDeviceQueue(ctx->device_, pick.family, 0, &ctx->queue_);
  pin_vulkan_libraries();
  if (import_host)
    ctx->host_import_ = reinterpret_cast<PFN_vkGetMemoryHostPointerPropertiesEXT>(
        vkGetDeviceProcAddr(ctx->device_, "vkGetMemoryHostPointerPropertiesEXT"));

  VkCommandPoolCreateInfo pci{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
  pci.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT | VK_COMMAND_POOL_CREATE_TRANSIENT_BIT;
  pci.queueFamilyIndex = pick.family;
  IFO_VK_TRY(vkCreateCommandPool(ctx->device_, &pci, nullptr, &ctx->command_pool_));
  VkFenceCreateInfo fci{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
  IFO_VK_TRY(vkCreateFence(ctx->device_, &fci, nullptr, &ctx->fence_));
  ctx->memory_limit_ = options.memory_limit;
  return ctx;
}

namespace {
// The host's MemAvailable (free memory and what the kernel can reclaim), bytes; 0 when unknown.
uint64_t host_available_bytes() {
  std::ifstream f("/proc/meminfo");
  std::string key;
  uint64_t kib = 0;
  while (f >> key >> kib) {
    if (key == "MemAvailable:") return kib * 1024;
    f.ignore(std::numeric_limits<std::streamsize>::max(), '\n');
  }
  const long pages = sysconf(_SC_AVPHYS_PAGES), page = sysconf(_SC_PAGESIZE);
  return pages > 0 && page > 0 ? uint64_t(pages) * uint64_t(page) : 0;
}
}  // namespace

ImageFormatLimits Context::image_format_limits(VkFormat format, VkImageUsageFlags usage) const {
  ImageFormatLimits l;
  VkImageFormatProperties p{};
  if (vkGetPhysicalDeviceImageFormatProperties(physical_, format, VK_IMAGE_TYPE_2D, VK_IMAGE_TILING_OPTIMAL, usage, 0,
                                               &p) != VK_SUCCESS)
    return l;
  l.supported = true;
  l.max_width = p.maxExtent.width;
  l.max_height = p.maxExtent.height;
  l.max_bytes = p.maxResourceSize;
  return l;
}

uint64_t Context::image_memory_bytes(VkFormat format, VkImageUsageFlags usage, uint32_t width, uint32_t height) const {
  // (an image without memory bound costs nothing; vkGetDeviceImageMemoryRequirements would need
  // Vulkan 1.3)
  VkImageCreateInfo ci{VK_STRUCTURE_TYPE_IMAGE_CREATE_INFO};
  ci.imageType = VK_IMAGE_TYPE_2D;
  ci.format = format;
  ci.extent = {width, height, 1};
  ci.mipLevels = 1;
  ci.arrayLayers = 1;
  ci.samples = VK_SAMPLE_COUNT_1_BIT;
  ci.tiling = VK_IMAGE_TILING_OPTIMAL;
  ci.usage = usage;
  ci.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
  ci.initialLayout = VK_IMAGE_LAYOUT_UNDEFINED;
  VkImage image = VK_NULL_HANDLE;
  if (vkCreateImage(device_, &ci, nullptr, &image) != VK_SUCCESS) return 0;
  VkMemoryRequirements req;
  vkGetImageMemoryRequirements(device_, image, &req);
  vkDestroyImage(device_, image, nullptr);
  return req.size;
}

MemoryBudget Context::memory_budget() const {
  MemoryBudget b;
  if (cpu_device_) {
    if (const uint64_t host = host_available_bytes(); host > 0) {
      b.available = host;
      b.source = "the host's available memory";
    }
  }
  VkPhysicalDeviceMemoryBudgetPropertiesEXT mb{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_MEMORY_BUDGET_PROPERTIES_EXT};
  VkPhysicalDeviceMemoryProperties2 mp{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_MEMORY_PROPERTIES_2};
  if (memory_budget_ext_) mp.pNext = &mb;
  vkGetPhysicalDeviceMemoryProperties2(physical_, &mp);
  const VkPhysicalDeviceMemoryProperties& p = mp.memoryProperties;
  const bool from_host = *b.source != '\0';
  for (uint32_t i = 0; i < p.memoryHeapCount && !from_host; ++i) {
    if (!(p.memoryHeaps[i].flags & VK_MEMORY_HEAP_DEVICE_LOCAL_BIT)) continue;
    uint64_t avail = 0;
    if (memory_budget_ext_) {
      avail = mb.heapBudget[i] > mb.heapUsage[i] ? mb.heapBudget[i] - mb.heapUsage[i] : 0;
    } else {
      const uint64_t held = memory_in_use();
      avail = p.memoryHeaps[i].size > held ? p.memoryHeaps[i].size - held : 0;
    }
    if (avail > b.available) {
      b.available = avail;
      b.source = memory_budget_ext_ ? "the driver's memory budget" : "the device heap";
    }
  }
  return b;
}

Context::~Context() {
  if (device_) {
    vkDeviceWaitIdle(device_);
    if (fence_) vkDestroyFence(device_, fence_, nullptr);
    if (command_pool_) vkDestroyCommandPool(device_, command_pool_, nullptr);
    vkDestroyDevice(device_, nullptr);
  }
  if (messenger_) {
    auto fn = reinterpret_cast<PFN_vkDestroyDebugUtilsMessengerEXT>(
        vkGetInstanceProcAddr(instance_, "vkDestroyDebugUtilsMessengerEXT"));
    if (fn) fn(instance_, messenger_, nullptr);
  }
  if (surface_) vkDestroySurfaceKHR(instance_, surface_, nullptr);
  if (instance_) vkDestroyInstance(instance_, nullptr);
}

Result<VkCommandBuffer> Context::begin_commands() {
  VkCommandBufferAllocateInfo ai{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
  ai.commandPool = command_pool_;
  ai.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
  ai.commandBufferCount = 1;
  VkCommandBuffer cb = VK_NULL_HANDLE;
  IFO_VK_TRY(vkAllocateCommandBuffers(device_, &ai, &cb));
  VkCommandBufferBeginInfo bi{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
  bi.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
  if (VkResult r = vkBeginCommandBuffer(cb, &bi); r != VK_SUCCESS) {
    free_commands(cb);
    IFO_VK_TRY(r);
  }
  return cb;
}

Status Context::submit_and_wait(VkCommandBuffer cb) {
  // Until the submission, the buffer is ours to release whatever happens.
  auto refused = [&](VkResult r) {
    free_commands(cb);
    return r;
  };
  if (VkResult r = vkEndCommandBuffer(cb); r != VK_SUCCESS) IFO_VK_TRY(refused(r));
  VkSubmitInfo si{VK_STRUCTURE_TYPE_SUBMIT_INFO};
  si.commandBufferCount = 1;
  si.pCommandBuffers = &cb;
  if (VkResult r = vkQueueSubmit(queue_, 1, &si, fence_); r != VK_SUCCESS) IFO_VK_TRY(refused(r));
  // A failed wait is a lost device: the buffer may still be pending, so it is not released.
  IFO_VK_TRY(vkWaitForFences(device_, 1, &fence_, VK_TRUE, UINT64_MAX));
  IFO_VK_TRY(vkResetFences(device_, 1, &fence_));
  free_commands(cb);
  return Ok{};
}

void Context::free_commands(VkCommandBuffer cb) { vkFreeCommandBuffers(device_, command_pool_, 1, &cb); }

Status Context::submit_and_wait(const std::function<void(VkCommandBuffer)>& record) {
  IFO_TRY(cb, begin_commands());
  record(cb);
  return submit_and_wait(cb);
}

std::optional<uint32_t> Context::find_memory_type(uint32_t type_bits, VkMemoryPropertyFlags props) const {
  for (uint32_t i = 0; i < memory_props_.memoryTypeCount; ++i)
    if ((type_bits & (1u << i)) && (memory_props_.memoryTypes[i].propertyFlags & props) == props) return i;
  return std::nullopt;
}

size_t Context::validation_message_count() const {
  std::lock_guard lock(messages_mutex_);
  return messages_.size();
}

std::vector<std::string> Context::validation_messages() const {
  std::lock_guard lock(messages_mutex_);
  return messages_;
}

void Context::clear_validation_messages() {
  std::lock_guard lock(messages_mutex_);
  messages_.clear();
}

}  // namespace interfero::gpu
