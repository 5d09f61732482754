// The Vulkan device the renderer runs on: instance (with the Khronos
// validation layer when asked, counting every message it reports), the first
// Vulkan 1.1+ device with a graphics queue, timestamps, multiview and
// pipeline statistics, one command pool; plus buffer/image helpers.
// Headless: no surface, no swapchain.
//
// What the renderer uses beyond 1.1 (dynamic rendering, synchronization2,
// dynamic cull mode / front face, gl_Layer from the vertex stage) is core on a
// 1.3 device; on a 1.1 or 1.2 device (standalone headsets ship 1.1 drivers)
// it comes from VK_KHR_dynamic_rendering, VK_KHR_synchronization2,
// VK_EXT_extended_dynamic_state and VK_EXT_shader_viewport_index_layer, so
// the commands are called through the table `commands`, filled with the core or
// the extension entry points. TOONBAKE_VULKAN_API=1.1 takes the extension
// path on a 1.3 device too (instance API 1.1, so the validation layer checks
// 1.1 rules): how the tests cover it on lavapipe.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <vulkan/vulkan.h>

#include "toonbake/renderer.h"

namespace toonbake::rt {

void vkCheck(VkResult result, const char* what);

struct Buffer {
  VkBuffer buffer = VK_NULL_HANDLE;
  VkDeviceMemory memory = VK_NULL_HANDLE;
  VkDeviceSize size = 0;
  void* mapped = nullptr;  // host-visible buffers stay mapped
};

struct ImageResource {
  VkImage image = VK_NULL_HANDLE;
  VkDeviceMemory memory = VK_NULL_HANDLE;
  VkImageView view = VK_NULL_HANDLE;
  VkFormat format = VK_FORMAT_UNDEFINED;
};

// The commands that are core in 1.3 and extensions before it.
struct DeviceCommands {
  PFN_vkCmdBeginRendering beginRendering = nullptr;
  PFN_vkCmdEndRendering endRendering = nullptr;
  PFN_vkCmdPipelineBarrier2 pipelineBarrier2 = nullptr;
  PFN_vkCmdSetCullMode setCullMode = nullptr;
  PFN_vkCmdSetFrontFace setFrontFace = nullptr;
  PFN_vkCmdBindVertexBuffers2 bindVertexBuffers2 = nullptr;
  PFN_vkCmdWriteTimestamp2 writeTimestamp2 = nullptr;
};

// One descriptor write: `count` buffers (b) or images (i) into set/binding.
inline VkWriteDescriptorSet descriptorWrite(VkDescriptorSet set, uint32_t binding, VkDescriptorType type,
                                            const VkDescriptorBufferInfo* b, const VkDescriptorImageInfo* i = nullptr,
                                            uint32_t count = 1) {
  VkWriteDescriptorSet wr{VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
  wr.dstSet = set;
  wr.dstBinding = binding;
  wr.descriptorCount = count;
  wr.descriptorType = type;
  wr.pBufferInfo = b;
  wr.pImageInfo = i;
  return wr;
}

struct VulkanContext {
  VkInstance instance = VK_NULL_HANDLE;
  VkDebugUtilsMessengerEXT messenger = VK_NULL_HANDLE;
  VkPhysicalDevice physical = VK_NULL_HANDLE;
  VkDevice device = VK_NULL_HANDLE;
  VkQueue queue = VK_NULL_HANDLE;
  uint32_t queueFamily = 0;
  VkCommandPool commandPool = VK_NULL_HANDLE;
  VkPhysicalDeviceProperties properties{};
  VkPhysicalDeviceMemoryProperties memory{};
  std::string deviceName;
  uint32_t apiVersion = 0;     // the version the device is used at (min of instance and device)
  bool extensionPath = false;  // the 1.1 + extensions path (see above)
  DeviceCommands commands;
  bool validation = false;
  // multiDrawIndirect and drawIndirectFirstInstance: the GPU-driven path can run.
  bool gpuDrivenFeatures = false;
  uint32_t validationMessages = 0;         // warnings + errors reported by the layer
  std::vector<std::string> firstMessages;  // the first few, for the report

  VulkanContext(bool enableValidation);
  ~VulkanContext();
  VulkanContext(const VulkanContext&) = delete;
  VulkanContext& operator=(const VulkanContext&) = delete;

  Buffer createBuffer(VkDeviceSize size, VkBufferUsageFlags usage, bool hostVisible);
  // A device-local buffer holding `bytes` (copied through a staging buffer); none for no bytes.
  Buffer uploadBuffer(const std::vector<uint8_t>& bytes, VkBufferUsageFlags usage);
  VkDescriptorSetLayout createDescriptorSetLayout(const std::vector<VkDescriptorSetLayoutBinding>& bindings) const;
  VkDescriptorSet allocateDescriptorSet(VkDescriptorPool pool, VkDescriptorSetLayout layout) const;
  void destroy(Buffer& b);
  // Render targets get 2D_ARRAY views (multiview and the outline pass's
  // sampler2DArray need them), textures plain 2D views.
  ImageResource createImage(VkFormat format, uint32_t width, uint32_t height, uint32_t layers, VkImageUsageFlags usage,
                            VkImageAspectFlags aspect, VkImageViewType viewType, uint32_t mipLevels = 1);
  // Whether images of this format can have their mip chain made by linear blits.
  bool canBlitMips(VkFormat format) const;
  void destroy(ImageResource& image);
  // Records into a one-time command buffer, submits it and waits.
  template <typename F>
  void submitNow(F&& record) {
    VkCommandBuffer cmd = beginOneTime();
    record(cmd);
    endOneTime(cmd);
  }
  VkCommandBuffer beginOneTime();
  void endOneTime(VkCommandBuffer cmd);
  uint32_t memoryType(uint32_t bits, VkMemoryPropertyFlags flags) const;
  // "1.3 core" or "1.1 + extensions", with the device's version.
  std::string apiDescription() const;

  // One image barrier with synchronization2.
  void imageBarrier(VkCommandBuffer commandBuffer, VkImage image, VkImageAspectFlags aspect, uint32_t layers,
                    VkImageLayout from, VkImageLayout to, VkPipelineStageFlags2 srcStage, VkAccessFlags2 srcAccess,
                    VkPipelineStageFlags2 dstStage, VkAccessFlags2 dstAccess, uint32_t baseMip = 0,
                    uint32_t mipCount = 1) const;
};

}  // namespace toonbake::rt
