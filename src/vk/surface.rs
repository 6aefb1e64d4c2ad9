//! A window surface (VK_KHR_surface) created from a raw-window-handle window.

use super::{Device, Error, Instance, Result, VkContext};
use ash::vk;
use raw_window_handle::{HasDisplayHandle, HasWindowHandle, RawDisplayHandle};
use std::any::Any;
use std::ffi::c_char;
use std::sync::Arc;

/// Instance extensions a surface on `display` needs (for `InstanceDesc::surface_extensions`).
pub fn required_extensions(display: RawDisplayHandle) -> Result<&'static [*const c_char]> {
    ash_window::enumerate_required_extensions(display).ctx("finding the instance extensions for a window surface")
}

/// The device extensions a swapchain needs.
pub const SWAPCHAIN_EXTENSIONS: [*const c_char; 1] = [ash::khr::swapchain::NAME.as_ptr()];

pub struct Surface {
    pub(crate) instance: Arc<Instance>,
    pub(crate) loader: ash::khr::surface::Instance,
    pub(crate) raw: vk::SurfaceKHR,
    /// The window the surface draws into: kept alive as long as the surface, which the
    /// Vulkan spec requires of the native window.
    _window: Arc<dyn Any + Send + Sync>,
}

impl Surface {
    /// A surface for `window`. The instance must have been created with
    /// `required_extensions` of the window's display.
    pub fn new<W>(instance: &Arc<Instance>, window: Arc<W>) -> Result<Surface>
    where
        W: HasWindowHandle + HasDisplayHandle + Send + Sync + 'static,
    {
        let display = window.display_handle().map_err(|e| Error::Other(format!("the window has no display handle: {e}")))?;
        let handle = window.window_handle().map_err(|e| Error::Other(format!("the window has no window handle: {e}")))?;
        // SAFETY: both handles come from a live window that `_window` keeps alive until the
        // surface is destroyed; the instance was created with the display's extensions.
        let raw = unsafe { ash_window::create_surface(&instance.entry, &instance.raw, display.as_raw(), handle.as_raw(), None) }
            .ctx("creating the window surface")?;
        let loader = ash::khr::surface::Instance::new(&instance.entry, &instance.raw);
        Ok(Surface { instance: instance.clone(), loader, raw, _window: window })
    }

    /// Whether the device's queue can present to this surface.
    pub fn supported_by(&self, device: &Device) -> Result<bool> {
        // SAFETY: the physical device and the surface belong to the same live instance.
        unsafe { self.loader.get_physical_device_surface_support(device.physical, device.queue_family, self.raw) }
            .ctx("asking whether the device can present to the window")
    }
}

impl Drop for Surface {
    fn drop(&mut self) {
        // SAFETY: swapchains hold an Arc<Surface>, so none is alive; the instance outlives
        // the surface through `self.instance`, the window through `_window`.
        unsafe { self.loader.destroy_surface(self.raw, None) };
        let _ = &self.instance;
    }
}
