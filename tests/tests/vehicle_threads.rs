//! Many VehicleYaw instances on several threads, and repeated load/unload of the
//! library.

// Tests may unwrap: a failure is the test failing.
#![allow(clippy::unwrap_used)]

use eigengyro_tests::{open, outputs, quiet, vr, Raw};
use fmi_host::ffi::FMI2_OK;
use fmi_host::{Fmu, Instance};

/// Run the default lane change at `speed` for 6 s with 10 ms steps; the final outputs
/// as bits.
fn lane_change(fmu: &Fmu, speed: f64) -> Vec<u64> {
    let inst = fmu
        .instantiate(&format!("car at {speed}"), quiet())
        .unwrap();
    assert_eq!(inst.raw_set_reals(&[vr(fmu, "speed")], &[speed]), FMI2_OK);
    inst.raw_initialize();
    let mut t = 0.0;
    for _ in 0..600 {
        assert_eq!(inst.raw_step(t, 0.01), FMI2_OK);
        t += 0.01;
    }
    inst.raw_get_reals(&outputs(fmu))
        .1
        .iter()
        .map(|x| x.to_bits())
        .collect()
}

#[test]
fn instances_on_several_threads_run_in_parallel_and_match_a_sequential_run() {
    let fmu = open("VehicleYaw");
    let speeds: Vec<f64> = (0..16).map(|k| 10.0 + k as f64).collect();
    let sequential: Vec<Vec<u64>> = speeds.iter().map(|&u| lane_change(&fmu, u)).collect();
    let parallel: Vec<Vec<u64>> = std::thread::scope(|s| {
        let handles: Vec<_> = speeds
            .chunks(2)
            .map(|chunk| {
                let fmu = &fmu;
                s.spawn(move || {
                    chunk
                        .iter()
                        .map(|&u| lane_change(fmu, u))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().unwrap())
            .collect()
    });
    assert_eq!(parallel, sequential);
    // Different speeds give different results (the instances do not share state).
    assert_ne!(sequential[0], sequential[1]);
}

#[test]
fn interleaved_instances_do_not_disturb_each_other() {
    let fmu = open("VehicleYaw");
    let alone = lane_change(&fmu, 20.0);
    let insts: Vec<Instance> = (0..5)
        .map(|k| fmu.instantiate(&format!("i{k}"), quiet()).unwrap())
        .collect();
    for i in &insts {
        i.raw_initialize();
    }
    let mut t = 0.0;
    for _ in 0..600 {
        for i in &insts {
            assert_eq!(i.raw_step(t, 0.01), FMI2_OK);
        }
        t += 0.01;
    }
    let outs = outputs(&fmu);
    for i in &insts {
        let bits: Vec<u64> = i
            .raw_get_reals(&outs)
            .1
            .iter()
            .map(|x| x.to_bits())
            .collect();
        assert_eq!(bits, alone);
    }
}

#[test]
fn the_library_can_be_loaded_and_unloaded_repeatedly() {
    let mut first = None;
    for _ in 0..20 {
        // Each `open` unzips a fresh copy and loads its library; dropping the last
        // handle (the instance, then the `Fmu`) unloads it and removes the directory.
        let fmu = open("VehicleYaw");
        let unpacked = fmu.unpacked_dir().to_path_buf();
        let inst = fmu.instantiate("v", quiet()).unwrap();
        inst.raw_initialize();
        for k in 0..50 {
            assert_eq!(inst.raw_step(k as f64 * 0.01, 0.01), FMI2_OK);
        }
        let r = inst.raw_get_reals(&[vr(&fmu, "yaw_rate")]).1[0].to_bits();
        assert_eq!(*first.get_or_insert(r), r);
        drop(inst);
        drop(fmu);
        assert!(!unpacked.exists());
    }
}
