//! Helpers shared by the integration tests (each test file includes this as `mod support;`).

/// Fail, saying how to start it, unless a Slurm with an idle node answers `sinfo`.
pub fn slurm_is_up() {
    let o = std::process::Command::new("sinfo")
        .args(["-h", "-N", "-o", "%T"])
        .output();
    let up = o.as_ref().is_ok_and(|o| {
        let s = String::from_utf8_lossy(&o.stdout);
        o.status.success() && ["idle", "mix", "alloc"].iter().any(|w| s.contains(w))
    });
    assert!(
        up,
        "this test needs a running Slurm with an idle node: start the single-node cluster with \
         `bash scripts/slurm-local.sh start` (installs Debian's slurmctld, slurmd, slurm-client \
         and munge; .ci/run does this). sinfo said: {:?}",
        o.map(|o| format!(
            "{}{}",
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr)
        ))
    );
}
