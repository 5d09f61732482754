// See vk_context.h.
#include "vk_context.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace toonbake::rt {

void vkCheck(VkResult result, const char* what) {
  if (result != VK_SUCCESS)
    throw RenderError(std::string("Vulkan: ") + what + " failed (VkResult " + std::to_string(int(result)) + ")");
}

namespace {

VKAPI_ATTR VkBool32 VKAPI_CALL onMessage(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                         VkDebugUtilsMessageTypeFlagsEXT,
                                         const VkDebugUtilsMessengerCallbackDataEXT* data, void* user) {
  auto* ctx = static_cast<VulkanContext*>(user);
  if (severity >= VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT) {
    ++ctx->validationMessages;
    if (ctx->firstMessages.size() < 8) ctx->firstMessages.emplace_back(data->pMessage ? data->pMessage : "");
    std::fprintf(stderr, "toonbake: vulkan validation: %s\n", data->pMessage ? data->pMessage : "");
  }
  return VK_FALSE;
}

bool hasLayer(const char* name) {
  uint32_t n = 0;
  vkEnumerateInstanceLayerProperties(&n, nullptr);
  std::vector<VkLayerProperties> layers(n);
  vkEnumerateInstanceLayerProperties(&n, layers.data());
  for (const auto& l : layers)
    if (std::strcmp(l.layerName, name) == 0) return true;
  return false;
}

bool hasDeviceExtension(VkPhysicalDevice device, const char* name) {
  uint32_t n = 0;
  vkEnumerateDeviceExtensionProperties(device, nullptr, &n, nullptr);
  std::vector<VkExtensionProperties> extensions(n);
  vkEnumerateDeviceExtensionProperties(device, nullptr, &n, extensions.data());
  for (const auto& e : extensions)
    if (std::strcmp(e.extensionName, name) == 0) return true;
  return false;
}

// What a device below 1.3 (or TOONBAKE_VULKAN_API=1.1) needs enabled.
const std::vector<const char*>& extensionPathExtensions() {
  static const std::vector<const char*> names = {
      VK_KHR_DYNAMIC_RENDERING_EXTENSION_NAME,      VK_KHR_DEPTH_STENCIL_RESOLVE_EXTENSION_NAME,
      VK_KHR_CREATE_RENDERPASS_2_EXTENSION_NAME,    VK_KHR_SYNCHRONIZATION_2_EXTENSION_NAME,
      VK_EXT_EXTENDED_DYNAMIC_STATE_EXTENSION_NAME, VK_EXT_SHADER_VIEWPORT_INDEX_LAYER_EXTENSION_NAME};
  return names;
}

bool forcedExtensionPath() {
  const char* api = std::getenv("TOONBAKE_VULKAN_API");
  return api && std::strcmp(api, "1.1") == 0;
}

// TOONBAKE_VULKAN_NO_MULTI_DRAW_INDIRECT=1: treat the device as lacking
// multiDrawIndirect (how the GPU-driven path's fallback is tested on a
// device that has it).
bool multiDrawIndirectWithheld() {
  const char* v = std::getenv("TOONBAKE_VULKAN_NO_MULTI_DRAW_INDIRECT");
  return v && std::strcmp(v, "1") == 0;
}

template <typename F>
F deviceCommand(VkDevice device, const char* name) {
  auto f = reinterpret_cast<F>(vkGetDeviceProcAddr(device, name));
  if (!f) throw RenderError(std::string("Vulkan: the device has no ") + name);
  return f;
}

// Instance at the API the renderer targets, with the validation layer and a
// messenger counting its warnings and errors when asked.
void createInstance(VulkanContext& ctx, uint32_t apiVersion) {
  VkApplicationInfo app{VK_STRUCTURE_TYPE_APPLICATION_INFO};
  app.pApplicationName = "toonbake";
  app.apiVersion = apiVersion;
  std::vector<const char*> layers, extensions;
  if (ctx.validation) {
    if (!hasLayer("VK_LAYER_KHRONOS_validation"))
      throw RenderError("the Khronos validation layer is not installed (Debian: vulkan-validationlayers)");
    layers.push_back("VK_LAYER_KHRONOS_validation");
    extensions.push_back(VK_EXT_DEBUG_UTILS_EXTENSION_NAME);
  }
  VkDebugUtilsMessengerCreateInfoEXT debug{VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT};
  debug.messageSeverity =
      VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
  debug.messageType = VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT |
                      VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT;
  debug.pfnUserCallback = onMessage;
  debug.pUserData = &ctx;
  VkInstanceCreateInfo ici{VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO};
  ici.pApplicationInfo = &app;
  ici.enabledLayerCount = uint32_t(layers.size());
  ici.ppEnabledLayerNames = layers.data();
  ici.enabledExtensionCount = uint32_t(extensions.size());
  ici.ppEnabledExtensionNames = extensions.data();
  if (ctx.validation) ici.pNext = &debug;  // also covers vkCreateInstance itself
  vkCheck(vkCreateInstance(&ici, nullptr, &ctx.instance),
          "vkCreateInstance (is a Vulkan driver installed? Debian: mesa-vulkan-drivers)");
  if (ctx.validation) {
    auto create = reinterpret_cast<PFN_vkCreateDebugUtilsMessengerEXT>(
        vkGetInstanceProcAddr(ctx.instance, "vkCreateDebugUtilsMessengerEXT"));
    if (create) vkCheck(create(ctx.instance, &debug, nullptr, &ctx.messenger), "vkCreateDebugUtilsMessengerEXT");
  }
}

// The first queue family of the device that draws and has timestamps; -1 when none does.
int graphicsQueueWithTimestamps(VkPhysicalDevice device) {
  uint32_t n = 0;
  vkGetPhysicalDeviceQueueFamilyProperties(device, &n, nullptr);
  std::vector<VkQueueFamilyProperties> families(n);
  vkGetPhysicalDeviceQueueFamilyProperties(device, &n, families.data());
  for (uint32_t q = 0; q < n; ++q)
    if ((families[q].queueFlags & VK_QUEUE_GRAPHICS_BIT) && families[q].timestampValidBits > 0) return int(q);
  return -1;
}

// The first device that can run the renderer on either path (1.3 core, or
// 1.1/1.2 with the extension path's extensions), its queue family and the
// version it is used at; the error lists why each device was passed over.
void choosePhysicalDevice(VulkanContext& ctx, uint32_t instanceApi) {
  uint32_t count = 0;
  vkEnumeratePhysicalDevices(ctx.instance, &count, nullptr);
  std::vector<VkPhysicalDevice> devices(count);
  vkEnumeratePhysicalDevices(ctx.instance, &count, devices.data());
  std::string rejected;
  for (VkPhysicalDevice d : devices) {
    VkPhysicalDeviceProperties p;
    vkGetPhysicalDeviceProperties(d, &p);
    const uint32_t api = std::min(p.apiVersion, instanceApi);
    if (api < VK_API_VERSION_1_1) {
      rejected += std::string(rejected.empty() ? "" : "; ") + p.deviceName + ": Vulkan below 1.1";
      continue;
    }
    const bool viaExtensions = api < VK_API_VERSION_1_3;
    if (viaExtensions) {
      std::string missing;
      for (const char* e : extensionPathExtensions())
        if (!hasDeviceExtension(d, e)) missing += std::string(missing.empty() ? "" : ", ") + e;
      if (!missing.empty()) {
        rejected += std::string(rejected.empty() ? "" : "; ") + p.deviceName + ": lacks " + missing;
        continue;
      }
    }
    const int queueFamily = graphicsQueueWithTimestamps(d);
    if (queueFamily < 0) {
      rejected += std::string(rejected.empty() ? "" : "; ") + p.deviceName + ": no graphics queue with timestamps";
      continue;
    }
    ctx.physical = d;
    ctx.queueFamily = uint32_t(queueFamily);
    ctx.properties = p;
    ctx.apiVersion = api;
    ctx.extensionPath = viaExtensions;
    break;
  }
  if (!ctx.physical)
    throw RenderError(
        "no Vulkan 1.1+ device with a graphics queue and timestamps, and dynamic rendering, "
        "synchronization2 and extended dynamic state (core in 1.3, else as extensions)" +
        (rejected.empty() ? std::string(" (no device; lavapipe: mesa-vulkan-drivers)") : " (" + rejected + ")"));
  ctx.deviceName = ctx.properties.deviceName;
  vkGetPhysicalDeviceMemoryProperties(ctx.physical, &ctx.memory);
}

// What the device has of the features enabled only where present.
struct OptionalFeatures {
  VkBool32 shaderDrawParameters = VK_FALSE;  // gl_BaseInstance for instanced stereo
  VkBool32 maintenance4 = VK_FALSE;          // 1.3 path: relaxed stage interface matching
  VkBool32 multiDrawIndirect = VK_FALSE;     // the GPU-driven path (both)
  VkBool32 drawIndirectFirstInstance = VK_FALSE;
};

// Features: queried with the 1.1-era structs on the extension path (a 1.1
// device knows no VkPhysicalDeviceVulkan1{2,3}Features), with the core ones on
// 1.3; throws when the device lacks one the renderer needs.
OptionalFeatures queryFeatures(const VulkanContext& ctx) {
  const bool extensionPath = ctx.extensionPath;
  VkPhysicalDeviceVulkan13Features f13{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_3_FEATURES};
  VkPhysicalDeviceVulkan12Features f12{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_2_FEATURES};
  VkPhysicalDeviceMultiviewFeatures fMultiview{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_MULTIVIEW_FEATURES};
  VkPhysicalDeviceShaderDrawParametersFeatures fDrawParameters{
      VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_SHADER_DRAW_PARAMETERS_FEATURES};
  VkPhysicalDeviceDynamicRenderingFeaturesKHR fDynamicRendering{
      VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_DYNAMIC_RENDERING_FEATURES_KHR};
  VkPhysicalDeviceSynchronization2FeaturesKHR fSync2{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_SYNCHRONIZATION_2_FEATURES_KHR};
  VkPhysicalDeviceExtendedDynamicStateFeaturesEXT fDynamicState{
      VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_EXTENDED_DYNAMIC_STATE_FEATURES_EXT};
  VkPhysicalDeviceFeatures2 f2{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2};
  fMultiview.pNext = &fDrawParameters;
  if (extensionPath) {
    fDrawParameters.pNext = &fDynamicRendering;
    fDynamicRendering.pNext = &fSync2;
    fSync2.pNext = &fDynamicState;
  } else {
    fDrawParameters.pNext = &f12;
    f12.pNext = &f13;
  }
  f2.pNext = &fMultiview;
  vkGetPhysicalDeviceFeatures2(ctx.physical, &f2);
  const bool dynamicRendering = extensionPath ? fDynamicRendering.dynamicRendering : f13.dynamicRendering;
  const bool synchronization2 = extensionPath ? fSync2.synchronization2 : f13.synchronization2;
  const bool dynamicState = extensionPath ? bool(fDynamicState.extendedDynamicState) : true;  // core in 1.3
  // The extension has no feature bit; on 1.2+ enabling it needs both 1.2 output features.
  const bool outputLayer = extensionPath ? true : f12.shaderOutputLayer && f12.shaderOutputViewportIndex;
  if (!fMultiview.multiview || !dynamicRendering || !synchronization2 || !dynamicState ||
      !f2.features.pipelineStatisticsQuery || !f2.features.independentBlend || !outputLayer)
    throw RenderError(ctx.deviceName +
                      " lacks multiview, dynamic rendering, synchronization2, extended dynamic state, "
                      "pipeline statistics, independent blend or shader output layer");
  return {fDrawParameters.shaderDrawParameters, f13.maintenance4, f2.features.multiDrawIndirect,
          f2.features.drawIndirectFirstInstance};
}

// The logical device: the renderer's features and extensions enabled, chained
// as the path in use (extension structs, or the 1.2/1.3 core ones) needs.
void createDevice(VulkanContext& ctx, const OptionalFeatures& supported) {
  VkPhysicalDeviceFeatures2 e2{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2};
  e2.features.pipelineStatisticsQuery = VK_TRUE;
  e2.features.independentBlend = VK_TRUE;  // blend pipelines leave the normal target alone
  e2.features.multiDrawIndirect = supported.multiDrawIndirect;
  e2.features.drawIndirectFirstInstance = supported.drawIndirectFirstInstance;
  VkPhysicalDeviceMultiviewFeatures eMultiview{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_MULTIVIEW_FEATURES};
  eMultiview.multiview = VK_TRUE;
  VkPhysicalDeviceShaderDrawParametersFeatures eDrawParameters{
      VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_SHADER_DRAW_PARAMETERS_FEATURES};
  eDrawParameters.shaderDrawParameters = supported.shaderDrawParameters;  // gl_BaseInstance for instanced stereo
  VkPhysicalDeviceDynamicRenderingFeaturesKHR eDynamicRendering{
      VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_DYNAMIC_RENDERING_FEATURES_KHR};
  eDynamicRendering.dynamicRendering = VK_TRUE;
  VkPhysicalDeviceSynchronization2FeaturesKHR eSync2{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_SYNCHRONIZATION_2_FEATURES_KHR};
  eSync2.synchronization2 = VK_TRUE;
  VkPhysicalDeviceExtendedDynamicStateFeaturesEXT eDynamicState{
      VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_EXTENDED_DYNAMIC_STATE_FEATURES_EXT};
  eDynamicState.extendedDynamicState = VK_TRUE;
  VkPhysicalDeviceVulkan13Features e13{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_3_FEATURES};
  e13.dynamicRendering = VK_TRUE;
  e13.synchronization2 = VK_TRUE;
  // Relaxed stage interface matching: a vertex output an untextured fragment
  // shader does not read (its UV) is then not a validation warning.
  e13.maintenance4 = supported.maintenance4;
  VkPhysicalDeviceVulkan12Features e12{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_2_FEATURES};
  e12.shaderOutputLayer = VK_TRUE;  // the outline pass's layered draw
  e12.shaderOutputViewportIndex = VK_TRUE;
  VkPhysicalDeviceMaintenance4FeaturesKHR eMaintenance4{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_MAINTENANCE_4_FEATURES_KHR};
  eMaintenance4.maintenance4 = VK_TRUE;
  e2.pNext = &eMultiview;
  eMultiview.pNext = &eDrawParameters;
  std::vector<const char*> deviceExtensions;
  if (ctx.extensionPath) {
    eDrawParameters.pNext = &eDynamicRendering;
    eDynamicRendering.pNext = &eSync2;
    eSync2.pNext = &eDynamicState;
    deviceExtensions = extensionPathExtensions();
    // Optional: relaxed interface matching, as e13.maintenance4 above (without
    // it the layer reports the unread UV output as a performance warning).
    if (hasDeviceExtension(ctx.physical, VK_KHR_MAINTENANCE_4_EXTENSION_NAME)) {
      eDynamicState.pNext = &eMaintenance4;
      deviceExtensions.push_back(VK_KHR_MAINTENANCE_4_EXTENSION_NAME);
    }
  } else {
    eDrawParameters.pNext = &e12;
    e12.pNext = &e13;
    // The shaders are SPIR-V 1.3 (runnable on 1.1), whose gl_Layer needs this
    // extension's capability even where 1.2 made the feature core.
    if (!hasDeviceExtension(ctx.physical, VK_EXT_SHADER_VIEWPORT_INDEX_LAYER_EXTENSION_NAME))
      throw RenderError(ctx.deviceName + " lacks " VK_EXT_SHADER_VIEWPORT_INDEX_LAYER_EXTENSION_NAME);
    deviceExtensions.push_back(VK_EXT_SHADER_VIEWPORT_INDEX_LAYER_EXTENSION_NAME);
  }
  const float priority = 1.0f;
  VkDeviceQueueCreateInfo qci{VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO};
  qci.queueFamilyIndex = ctx.queueFamily;
  qci.queueCount = 1;
  qci.pQueuePriorities = &priority;
  VkDeviceCreateInfo dci{VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO};
  dci.pNext = &e2;
  dci.queueCreateInfoCount = 1;
  dci.pQueueCreateInfos = &qci;
  dci.enabledExtensionCount = uint32_t(deviceExtensions.size());
  dci.ppEnabledExtensionNames = deviceExtensions.data();
  vkCheck(vkCreateDevice(ctx.physical, &dci, nullptr, &ctx.device), "vkCreateDevice");
}

// The command table (see vk_context.h): the core entry points on 1.3, the extensions' otherwise.
DeviceCommands loadDeviceCommands(VkDevice device, bool core) {
  DeviceCommands c;
  c.beginRendering =
      deviceCommand<PFN_vkCmdBeginRendering>(device, core ? "vkCmdBeginRendering" : "vkCmdBeginRenderingKHR");
  c.endRendering = deviceCommand<PFN_vkCmdEndRendering>(device, core ? "vkCmdEndRendering" : "vkCmdEndRenderingKHR");
  c.pipelineBarrier2 =
      deviceCommand<PFN_vkCmdPipelineBarrier2>(device, core ? "vkCmdPipelineBarrier2" : "vkCmdPipelineBarrier2KHR");
  c.setCullMode = deviceCommand<PFN_vkCmdSetCullMode>(device, core ? "vkCmdSetCullMode" : "vkCmdSetCullModeEXT");
  c.setFrontFace = deviceCommand<PFN_vkCmdSetFrontFace>(device, core ? "vkCmdSetFrontFace" : "vkCmdSetFrontFaceEXT");
  c.bindVertexBuffers2 = deviceCommand<PFN_vkCmdBindVertexBuffers2>(
      device, core ? "vkCmdBindVertexBuffers2" : "vkCmdBindVertexBuffers2EXT");
  c.writeTimestamp2 =
      deviceCommand<PFN_vkCmdWriteTimestamp2>(device, core ? "vkCmdWriteTimestamp2" : "vkCmdWriteTimestamp2KHR");
  return c;
}

// One pool on the queue family whose buffers can be reset (the renderer re-records its frame buffer).
void createCommandPool(VulkanContext& ctx) {
  VkCommandPoolCreateInfo pci{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
  pci.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
  pci.queueFamilyIndex = ctx.queueFamily;
  vkCheck(vkCreateCommandPool(ctx.device, &pci, nullptr, &ctx.commandPool), "vkCreateCommandPool");
}

}  // namespace

VulkanContext::VulkanContext(bool enableValidation) : validation(enableValidation) {
  const uint32_t instanceApi = forcedExtensionPath() ? VK_API_VERSION_1_1 : VK_API_VERSION_1_3;
  createInstance(*this, instanceApi);
  choosePhysicalDevice(*this, instanceApi);
  OptionalFeatures features = queryFeatures(*this);
  if (multiDrawIndirectWithheld()) features.multiDrawIndirect = VK_FALSE;
  createDevice(*this, features);
  gpuDrivenFeatures = features.multiDrawIndirect && features.drawIndirectFirstInstance;
  commands = loadDeviceCommands(device, !extensionPath);
  vkGetDeviceQueue(device, queueFamily, 0, &queue);
  createCommandPool(*this);
}

VulkanContext::~VulkanContext() {
  if (device) {
    vkDeviceWaitIdle(device);
    vkDestroyCommandPool(device, commandPool, nullptr);
    vkDestroyDevice(device, nullptr);
  }
  if (messenger) {
    auto destroyFn = reinterpret_cast<PFN_vkDestroyDebugUtilsMessengerEXT>(
        vkGetInstanceProcAddr(instance, "vkDestroyDebugUtilsMessengerEXT"));
    if (destroyFn) destroyFn(instance, messenger, nullptr);
  }
  if (instance) vkDestroyInstance(instance, nullptr);
}

uint32_t VulkanContext::memoryType(uint32_t bits, VkMemoryPropertyFlags flags) const {
  for (uint32_t i = 0; i < memory.memoryTypeCount; ++i)
    if ((bits & (1u << i)) && (memory.memoryTypes[i].propertyFlags & flags) == flags) return i;
  throw RenderError("no suitable Vulkan memory type");
}

Buffer VulkanContext::uploadBuffer(const std::vector<uint8_t>& bytes, VkBufferUsageFlags usage) {
  if (bytes.empty()) return Buffer{};
  Buffer b = createBuffer(bytes.size(), usage | VK_BUFFER_USAGE_TRANSFER_DST_BIT, false);
  Buffer staging = createBuffer(bytes.size(), VK_BUFFER_USAGE_TRANSFER_SRC_BIT, true);
  std::memcpy(staging.mapped, bytes.data(), bytes.size());
  submitNow([&](VkCommandBuffer c) {
    VkBufferCopy region{0, 0, staging.size};
    vkCmdCopyBuffer(c, staging.buffer, b.buffer, 1, &region);
  });
  destroy(staging);
  return b;
}

VkDescriptorSetLayout VulkanContext::createDescriptorSetLayout(
    const std::vector<VkDescriptorSetLayoutBinding>& bindings) const {
  VkDescriptorSetLayoutCreateInfo ci{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
  ci.bindingCount = uint32_t(bindings.size());
  ci.pBindings = bindings.data();
  VkDescriptorSetLayout l;
  vkCheck(vkCreateDescriptorSetLayout(device, &ci, nullptr, &l), "vkCreateDescriptorSetLayout");
  return l;
}

VkDescriptorSet VulkanContext::allocateDescriptorSet(VkDescriptorPool pool, VkDescriptorSetLayout layout) const {
  VkDescriptorSetAllocateInfo ai{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO};
  ai.descriptorPool = pool;
  ai.descriptorSetCount = 1;
  ai.pSetLayouts = &layout;
  VkDescriptorSet s;
  vkCheck(vkAllocateDescriptorSets(device, &ai, &s), "vkAllocateDescriptorSets");
  return s;
}

Buffer VulkanContext::createBuffer(VkDeviceSize size, VkBufferUsageFlags usage, bool hostVisible) {
  Buffer b;
  b.size = size < 16 ? 16 : size;
  VkBufferCreateInfo bci{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
  bci.size = b.size;
  bci.usage = usage;
  vkCheck(vkCreateBuffer(device, &bci, nullptr, &b.buffer), "vkCreateBuffer");
  VkMemoryRequirements req;
  vkGetBufferMemoryRequirements(device, b.buffer, &req);
  VkMemoryAllocateInfo mai{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
  mai.allocationSize = req.size;
  mai.memoryTypeIndex = memoryType(
      req.memoryTypeBits, hostVisible ? VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT
                                      : VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT);
  vkCheck(vkAllocateMemory(device, &mai, nullptr, &b.memory), "vkAllocateMemory");
  vkCheck(vkBindBufferMemory(device, b.buffer, b.memory, 0), "vkBindBufferMemory");
  if (hostVisible) vkCheck(vkMapMemory(device, b.memory, 0, VK_WHOLE_SIZE, 0, &b.mapped), "vkMapMemory");
  return b;
}

void VulkanContext::destroy(Buffer& b) {
  if (b.buffer) vkDestroyBuffer(device, b.buffer, nullptr);
  if (b.memory) vkFreeMemory(device, b.memory, nullptr);
  b = Buffer{};
}

bool VulkanContext::canBlitMips(VkFormat format) const {
  VkFormatProperties p;
  vkGetPhysicalDeviceFormatProperties(physical, format, &p);
  const VkFormatFeatureFlags need = VK_FORMAT_FEATURE_BLIT_SRC_BIT | VK_FORMAT_FEATURE_BLIT_DST_BIT |
                                    VK_FORMAT_FEATURE_SAMPLED_IMAGE_FILTER_LINEAR_BIT;
  return (p.optimalTilingFeatures & need) == need;
}

ImageResource VulkanContext::createImage(VkFormat format, uint32_t width, uint32_t height, uint32_t layers,
                                         VkImageUsageFlags usage, VkImageAspectFlags aspect, VkImageViewType viewType,
                                         uint32_t mipLevels) {
  ImageResource r;
  r.format = format;
  VkImageCreateInfo ici{VK_STRUCTURE_TYPE_IMAGE_CREATE_INFO};
  ici.imageType = VK_IMAGE_TYPE_2D;
  ici.format = format;
  ici.extent = {width, height, 1};
  ici.mipLevels = mipLevels;
  ici.arrayLayers = layers;
  ici.samples = VK_SAMPLE_COUNT_1_BIT;
  ici.tiling = VK_IMAGE_TILING_OPTIMAL;
  ici.usage = usage;
  ici.initialLayout = VK_IMAGE_LAYOUT_UNDEFINED;
  vkCheck(vkCreateImage(device, &ici, nullptr, &r.image), "vkCreateImage");
  VkMemoryRequirements req;
  vkGetImageMemoryRequirements(device, r.image, &req);
  VkMemoryAllocateInfo mai{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
  mai.allocationSize = req.size;
  mai.memoryTypeIndex = memoryType(req.memoryTypeBits, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT);
  vkCheck(vkAllocateMemory(device, &mai, nullptr, &r.memory), "vkAllocateMemory");
  vkCheck(vkBindImageMemory(device, r.image, r.memory, 0), "vkBindImageMemory");
  VkImageViewCreateInfo vci{VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO};
  vci.image = r.image;
  vci.viewType = viewType;
  vci.format = format;
  vci.subresourceRange = {aspect, 0, mipLevels, 0, layers};
  vkCheck(vkCreateImageView(device, &vci, nullptr, &r.view), "vkCreateImageView");
  return r;
}

void VulkanContext::destroy(ImageResource& image) {
  if (image.view) vkDestroyImageView(device, image.view, nullptr);
  if (image.image) vkDestroyImage(device, image.image, nullptr);
  if (image.memory) vkFreeMemory(device, image.memory, nullptr);
  image = ImageResource{};
}

VkCommandBuffer VulkanContext::beginOneTime() {
  VkCommandBufferAllocateInfo ai{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
  ai.commandPool = commandPool;
  ai.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
  ai.commandBufferCount = 1;
  VkCommandBuffer cmd;
  vkCheck(vkAllocateCommandBuffers(device, &ai, &cmd), "vkAllocateCommandBuffers");
  VkCommandBufferBeginInfo bi{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
  bi.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
  vkCheck(vkBeginCommandBuffer(cmd, &bi), "vkBeginCommandBuffer");
  return cmd;
}

void VulkanContext::endOneTime(VkCommandBuffer cmd) {
  vkCheck(vkEndCommandBuffer(cmd), "vkEndCommandBuffer");
  VkSubmitInfo si{VK_STRUCTURE_TYPE_SUBMIT_INFO};
  si.commandBufferCount = 1;
  si.pCommandBuffers = &cmd;
  vkCheck(vkQueueSubmit(queue, 1, &si, VK_NULL_HANDLE), "vkQueueSubmit");
  vkCheck(vkQueueWaitIdle(queue), "vkQueueWaitIdle");
  vkFreeCommandBuffers(device, commandPool, 1, &cmd);
}

std::string VulkanContext::apiDescription() const {
  return std::string(extensionPath ? "1.1 + extensions" : "1.3 core") + " (device Vulkan " +
         std::to_string(VK_API_VERSION_MAJOR(apiVersion)) + "." + std::to_string(VK_API_VERSION_MINOR(apiVersion)) +
         ")";
}

void VulkanContext::imageBarrier(VkCommandBuffer commandBuffer, VkImage image, VkImageAspectFlags aspect,
                                 uint32_t layers, VkImageLayout from, VkImageLayout to, VkPipelineStageFlags2 srcStage,
                                 VkAccessFlags2 srcAccess, VkPipelineStageFlags2 dstStage, VkAccessFlags2 dstAccess,
                                 uint32_t baseMip, uint32_t mipCount) const {
  VkImageMemoryBarrier2 b{VK_STRUCTURE_TYPE_IMAGE_MEMORY_BARRIER_2};
  b.srcStageMask = srcStage;
  b.srcAccessMask = srcAccess;
  b.dstStageMask = dstStage;
  b.dstAccessMask = dstAccess;
  b.oldLayout = from;
  b.newLayout = to;
  b.srcQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
  b.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
  b.image = image;
  b.subresourceRange = {aspect, baseMip, mipCount, 0, layers};
  VkDependencyInfo dep{VK_STRUCTURE_TYPE_DEPENDENCY_INFO};
  dep.imageMemoryBarrierCount = 1;
  dep.pImageMemoryBarriers = &b;
  commands.pipelineBarrier2(commandBuffer, &dep);
}

}  // namespace toonbake::rt
