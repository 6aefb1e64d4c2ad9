//! The frame graph's buffer declarations (render/graph.rs, derived by vk/sync.rs) on the
//! device, under synchronization validation: frames of passes that write and read
//! buffers (an upload, a copy, a copy for the host) give the bytes written and no
//! message when every pass declares what it uses; the same frames with one read left
//! undeclared are reported, so validation does check what the declarations order.

use ash::vk::BufferUsageFlags as Usage;
use gpu_allocator::MemoryLocation;
use kagami::render::graph::{Frame, Use};
use kagami::render::Context;
use kagami::vk::{Access, Buffer, DeviceChoice, Submitter};

/// Words per buffer.
const WORDS: usize = 1024;
/// Frames in a row: the second and third rewrite what the one before read.
const FRAMES: u32 = 3;

/// Runs FRAMES frames of upload (staging -> a), copy (a -> b) and readback (b -> host),
/// the copy declaring its read of `a` only when `declare_copy_source`; returns what the
/// host read after each frame.
fn run_frames(ctx: &Context, declare_copy_source: bool) -> Vec<Vec<u32>> {
    let device = &ctx.device;
    let bytes = (WORDS * 4) as u64;
    let a = Buffer::new(device, "graph test a", bytes, Usage::TRANSFER_SRC | Usage::TRANSFER_DST, MemoryLocation::GpuOnly).unwrap();
    let b = Buffer::new(device, "graph test b", bytes, Usage::TRANSFER_SRC | Usage::TRANSFER_DST, MemoryLocation::GpuOnly).unwrap();
    let host = Buffer::new(device, "graph test host", bytes, Usage::TRANSFER_DST, MemoryLocation::GpuToCpu).unwrap();
    let mut submitter = Submitter::new(device).unwrap();
    let mut read = Vec::new();
    for f in 0..FRAMES {
        // Word i of frame f: distinct across frames and words.
        let data: Vec<u32> = (0..WORDS as u32).map(|i| f * 0x10000 + i).collect();
        let staging = Buffer::with_data(device, "graph test staging", Usage::TRANSFER_SRC, bytemuck::cast_slice(&data)).unwrap();
        submitter
            .run(|rec| {
                let mut g = Frame::new();
                g.pass("upload", vec![Use::buffer(&staging, Access::TransferSrc), Use::buffer(&a, Access::TransferDst)], |rec| {
                    rec.copy_buffer(&staging, 0, &a, bytes);
                    Ok(())
                });
                let mut uses = vec![Use::buffer(&b, Access::TransferDst)];
                if declare_copy_source {
                    uses.push(Use::buffer(&a, Access::TransferSrc));
                }
                g.pass("copy", uses, |rec| {
                    rec.copy_buffer(&a, 0, &b, bytes);
                    Ok(())
                });
                g.pass("readback", vec![Use::buffer(&b, Access::TransferSrc), Use::to_host(&host, Access::TransferDst)], |rec| {
                    rec.copy_buffer(&b, 0, &host, bytes);
                    Ok(())
                });
                g.record(rec).map_err(|e| kagami::vk::Error::Other(e.to_string()))
            })
            .unwrap();
        read.push(bytemuck::cast_slice::<u8, u32>(&host.mapped().unwrap()[..WORDS * 4]).to_vec());
    }
    read
}

#[test]
fn declared_buffer_passes_give_the_bytes_and_no_validation_message() {
    let ctx = Context::new(true, DeviceChoice::Auto).expect("a Vulkan device");
    let read = run_frames(&ctx, true);
    for (f, words) in read.iter().enumerate() {
        let want: Vec<u32> = (0..WORDS as u32).map(|i| f as u32 * 0x10000 + i).collect();
        assert_eq!(words, &want, "frame {f}");
    }
    assert_eq!(ctx.validation_messages(), 0, "validation messages were reported");
}

#[test]
fn an_undeclared_buffer_read_is_reported_by_validation() {
    let ctx = Context::new(true, DeviceChoice::Auto).expect("a Vulkan device");
    run_frames(&ctx, false);
    assert!(ctx.validation_messages() > 0, "the copy read `a` right after the upload wrote it with no barrier, and validation said nothing");
}
