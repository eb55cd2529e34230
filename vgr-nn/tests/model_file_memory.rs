//! Issue 14, D9: a 112-byte model file claiming sizes [16383, 16384] cost
//! 2 GiB of memory before it was refused, because validation built the
//! network to count its parameters. Here the load runs in a child process
//! whose address space is capped at 1.5 GiB (`ulimit -v`): building the
//! network aborts the child, counting its parameters does not.
#![cfg(all(unix, feature = "serde"))]

use std::process::Command;

const CHILD: &str = "VGR_NN_MODEL_FILE_MEMORY_CHILD";
const TEST: &str = "a_huge_claimed_network_is_refused_in_little_memory";

#[test]
fn a_huge_claimed_network_is_refused_in_little_memory() {
    if std::env::var_os(CHILD).is_some() {
        let text = r#"{"sizes":[16383,16384],"params":[],"input_norm":{"offset":[],"scale":[]},"output_norm":{"offset":[],"scale":[]}}"#;
        let result = serde_json::from_str::<vgr_nn::Mlp>(text);
        assert!(result.is_err());
        return;
    }
    let exe = std::env::current_exe().expect("the test binary");
    let status = Command::new("sh")
        .arg("-c")
        .arg(r#"ulimit -v 1572864 && exec "$0" --exact "$1" --test-threads=1"#)
        .arg(exe)
        .arg(TEST)
        .env(CHILD, "1")
        .status()
        .expect("sh runs");
    assert!(
        status.success(),
        "the child ran out of memory loading the file: {status}"
    );
}
