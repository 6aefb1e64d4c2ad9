//! Vulkan instance, optional Khronos validation (synchronization validation on) and a
//! debug messenger that prints and counts every warning and error.

use super::{Error, Result, VkContext};
use ash::vk;
use std::ffi::{c_void, CStr};
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::Arc;

const VALIDATION_LAYER: &CStr = c"VK_LAYER_KHRONOS_validation";

/// What the instance is created with.
#[derive(Clone, Copy, Debug, Default)]
pub struct InstanceDesc {
    /// Enable VK_LAYER_KHRONOS_validation with synchronization validation.
    pub validation: bool,
    /// Extensions a window surface needs (from `ash_window::enumerate_required_extensions`).
    pub surface_extensions: &'static [*const std::ffi::c_char],
}

/// Counts of messages the debug messenger saw. Loader messages (the loader reporting,
/// for example, that an environment variable added a layer) are counted apart:
/// they say nothing about kagami's use of Vulkan.
#[derive(Debug, Default)]
pub struct MessageCounts {
    pub errors: AtomicU32,
    pub warnings: AtomicU32,
    pub loader: AtomicU32,
}

impl MessageCounts {
    /// Validation errors plus warnings seen so far (loader messages excluded).
    pub fn validation_total(&self) -> u32 {
        self.errors.load(Ordering::SeqCst) + self.warnings.load(Ordering::SeqCst)
    }
}

pub struct Instance {
    pub(crate) entry: ash::Entry,
    pub(crate) raw: ash::Instance,
    debug: Option<(ash::ext::debug_utils::Instance, vk::DebugUtilsMessengerEXT)>,
    /// Boxed so its address, handed to the driver as user data, never moves.
    counts: Arc<MessageCounts>,
    pub validation: bool,
}

unsafe extern "system" fn debug_callback(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    _types: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    user: *mut c_void,
) -> vk::Bool32 {
    // SAFETY: the driver passes a valid callback-data pointer for the duration of the
    // call; `user` is the `MessageCounts` the Instance keeps alive until the messenger
    // is destroyed.
    let (id, msg, counts) = unsafe {
        let d = &*data;
        let id = if d.p_message_id_name.is_null() { "".into() } else { CStr::from_ptr(d.p_message_id_name).to_string_lossy() };
        let msg = if d.p_message.is_null() { "".into() } else { CStr::from_ptr(d.p_message).to_string_lossy() };
        (id.into_owned(), msg.into_owned(), &*(user as *const MessageCounts))
    };
    let loader = id == "Loader Message" || id.is_empty() && msg.starts_with("loader");
    let level = if severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::ERROR) {
        "ERROR"
    } else if severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::WARNING) {
        "WARNING"
    } else {
        "INFO"
    };
    if loader {
        counts.loader.fetch_add(1, Ordering::SeqCst);
        eprintln!("vulkan loader {level}: {msg}");
    } else {
        match level {
            "ERROR" => counts.errors.fetch_add(1, Ordering::SeqCst),
            _ => counts.warnings.fetch_add(1, Ordering::SeqCst),
        };
        eprintln!("validation {level}: [{id}] {msg}");
    }
    vk::FALSE
}

impl Instance {
    pub fn new(desc: &InstanceDesc) -> Result<Arc<Instance>> {
        // SAFETY: loading libvulkan runs its initialisers; the library is the system's
        // Vulkan loader, which is designed to be loaded this way.
        let entry = unsafe { ash::Entry::load() }.map_err(|e| Error::NoLoader(e.to_string()))?;

        let mut layers = Vec::new();
        let mut extensions: Vec<*const std::ffi::c_char> = desc.surface_extensions.to_vec();
        if desc.validation {
            // SAFETY: plain enumeration, no handles involved.
            let available = unsafe { entry.enumerate_instance_layer_properties() }.ctx("enumerating instance layers")?;
            let found = available.iter().any(|l| l.layer_name_as_c_str().is_ok_and(|n| n == VALIDATION_LAYER));
            if !found {
                return Err(Error::NoValidationLayer);
            }
            layers.push(VALIDATION_LAYER.as_ptr());
            extensions.push(ash::ext::debug_utils::NAME.as_ptr());
        }

        let app = vk::ApplicationInfo::default()
            .application_name(c"kagami")
            .engine_name(c"kagami")
            .api_version(vk::API_VERSION_1_3);
        let enables = [vk::ValidationFeatureEnableEXT::SYNCHRONIZATION_VALIDATION];
        let mut features = vk::ValidationFeaturesEXT::default().enabled_validation_features(&enables);
        let counts = Arc::new(MessageCounts::default());
        let messenger_info = || vk::DebugUtilsMessengerCreateInfoEXT::default()
            .message_severity(vk::DebugUtilsMessageSeverityFlagsEXT::WARNING | vk::DebugUtilsMessageSeverityFlagsEXT::ERROR)
            .message_type(
                vk::DebugUtilsMessageTypeFlagsEXT::GENERAL
                    | vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
                    | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE,
            )
            .pfn_user_callback(Some(debug_callback))
            .user_data(Arc::as_ptr(&counts) as *mut c_void);
        let mut chained_messenger = messenger_info();
        let mut info = vk::InstanceCreateInfo::default()
            .application_info(&app)
            .enabled_layer_names(&layers)
            .enabled_extension_names(&extensions);
        if desc.validation {
            // Chained so that instance creation and destruction are validated too.
            info = info.push_next(&mut features).push_next(&mut chained_messenger);
        }
        // SAFETY: every pointer in `info` refers to locals that outlive the call.
        let raw = unsafe { entry.create_instance(&info, None) }.map_err(|result| match result {
            vk::Result::ERROR_INCOMPATIBLE_DRIVER => Error::NoDevice,
            vk::Result::ERROR_LAYER_NOT_PRESENT => Error::NoValidationLayer,
            result => Error::Vk { what: "creating the Vulkan instance", result },
        })?;

        let debug = if desc.validation {
            let loader = ash::ext::debug_utils::Instance::new(&entry, &raw);
            // SAFETY: `raw` is a live instance created with VK_EXT_debug_utils enabled.
            let messenger = unsafe { loader.create_debug_utils_messenger(&messenger_info(), None) };
            match messenger {
                Ok(m) => Some((loader, m)),
                Err(result) => {
                    // SAFETY: nothing was created from the instance yet.
                    unsafe { raw.destroy_instance(None) };
                    return Err(Error::Vk { what: "creating the debug messenger", result });
                }
            }
        } else {
            None
        };
        Ok(Arc::new(Instance { entry, raw, debug, counts, validation: desc.validation }))
    }

    /// Messages the validation layer reported so far.
    pub fn messages(&self) -> &MessageCounts {
        &self.counts
    }

    /// A handle on the counts that outlives the instance, so that messages raised while
    /// objects are destroyed are still seen.
    pub fn message_counts(&self) -> Arc<MessageCounts> {
        self.counts.clone()
    }

    pub fn raw(&self) -> &ash::Instance {
        &self.raw
    }

    pub fn entry(&self) -> &ash::Entry {
        &self.entry
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        // SAFETY: every child (devices, surfaces) holds an Arc<Instance>, so none is alive here.
        unsafe {
            if let Some((loader, messenger)) = self.debug.take() {
                loader.destroy_debug_utils_messenger(messenger, None);
            }
            self.raw.destroy_instance(None);
        }
    }
}
