// The Vulkan device the renderer runs on: instance (with the Khronos
// validation layer when asked, counting every message it reports), the first
// device offering Vulkan 1.3 with multiview, dynamic rendering and pipeline
// statistics, one graphics queue, one command pool; plus buffer/image helpers.
// Headless: no surface, no swapchain.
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
  bool validation = false;
  uint32_t validationMessages = 0;       // warnings + errors reported by the layer
  std::vector<std::string> firstMessages;  // the first few, for the report

  VulkanContext(bool enableValidation);
  ~VulkanContext();
  VulkanContext(const VulkanContext&) = delete;
  VulkanContext& operator=(const VulkanContext&) = delete;

  Buffer createBuffer(VkDeviceSize size, VkBufferUsageFlags usage, bool hostVisible);
  void destroy(Buffer& b);
  // Render targets get 2D_ARRAY views (multiview and the outline pass's
  // sampler2DArray need them), textures plain 2D views.
  ImageResource createImage(VkFormat format, uint32_t width, uint32_t height, uint32_t layers, VkImageUsageFlags usage,
                            VkImageAspectFlags aspect, VkImageViewType viewType);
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
};

// One image barrier with synchronization2.
void imageBarrier(VkCommandBuffer cmd, VkImage image, VkImageAspectFlags aspect, uint32_t layers, VkImageLayout from,
                  VkImageLayout to, VkPipelineStageFlags2 srcStage, VkAccessFlags2 srcAccess, VkPipelineStageFlags2 dstStage,
                  VkAccessFlags2 dstAccess);

}  // namespace toonbake::rt
