//! The wasm ABI: plain `extern "C"` functions over numbers, with bytes
//! passed through buffers the module owns. The page writes a command and
//! its inputs into the buffers [`hs_input`] hands out, calls [`hs_call`],
//! and reads the JSON answer at [`hs_output`] and the frame and map at
//! [`hs_frame`] and [`hs_map`]. Everything else is [`crate::App`].
//!
//! The exports compile on every target so that clippy and the tests see
//! them; only on wasm32 is a `usize` a pointer the page can use.

use std::cell::RefCell;

use crate::app::{App, Inputs};

/// Input slots: the command, then the scene's `.glb`, sidecar and
/// navmesh, then the payload (an episode, a recording or chunks).
const SLOTS: usize = 5;
/// The largest input a slot takes (the assets' limit plus headroom).
const MAX_INPUT: usize = 128 << 20;

thread_local! {
    static APP: RefCell<App> = RefCell::new(App::default());
    static INPUT: RefCell<[Vec<u8>; SLOTS]> = RefCell::new(Default::default());
    static OUTPUT: RefCell<String> = const { RefCell::new(String::new()) };
}

/// Makes input `slot` `len` bytes long (zeroed) and returns where to write
/// them; 0 for a slot that does not exist or a length over the limit.
#[allow(unsafe_code)] // `no_mangle` is the only way to export a plain wasm function
#[unsafe(no_mangle)]
pub extern "C" fn hs_input(slot: u32, len: u32) -> usize {
    let (slot, len) = (slot as usize, len as usize);
    if slot >= SLOTS || len > MAX_INPUT {
        return 0;
    }
    INPUT.with(|i| {
        let buf = &mut i.borrow_mut()[slot];
        buf.clear();
        buf.resize(len, 0);
        buf.as_mut_ptr() as usize
    })
}

/// Runs the command in slot 0 with the other slots as its inputs; returns
/// the answer's length in bytes (read it at [`hs_output`]). The asset and
/// payload slots are emptied.
#[allow(unsafe_code)] // see `hs_input`
#[unsafe(no_mangle)]
pub extern "C" fn hs_call() -> usize {
    let (command, inputs) = INPUT.with(|i| {
        let mut i = i.borrow_mut();
        let [c, glb, semantic, navmesh, payload] = std::mem::take(&mut *i);
        (
            c,
            Inputs {
                glb,
                semantic,
                navmesh,
                payload,
            },
        )
    });
    let answer = APP.with(|a| a.borrow_mut().call(&command, &inputs));
    OUTPUT.with(|o| {
        let mut o = o.borrow_mut();
        *o = answer;
        o.len()
    })
}

/// Where the last answer's UTF-8 JSON is.
#[allow(unsafe_code)] // see `hs_input`
#[unsafe(no_mangle)]
pub extern "C" fn hs_output() -> usize {
    OUTPUT.with(|o| o.borrow().as_ptr() as usize)
}

/// Where the current first-person frame is (640×480 RGBA), 0 if none.
#[allow(unsafe_code)] // see `hs_input`
#[unsafe(no_mangle)]
pub extern "C" fn hs_frame() -> usize {
    APP.with(|a| a.borrow().frame.as_ref().map_or(0, |f| f.as_ptr() as usize))
}

/// Where the current top-down map is (RGBA, its size in the last answer), 0 if none.
#[allow(unsafe_code)] // see `hs_input`
#[unsafe(no_mangle)]
pub extern "C" fn hs_map() -> usize {
    APP.with(|a| {
        a.borrow()
            .map
            .as_ref()
            .map_or(0, |m| m.rgba.as_ptr() as usize)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slots_and_limits() {
        assert_eq!(hs_input(SLOTS as u32, 4), 0);
        assert_eq!(hs_input(0, (MAX_INPUT + 1) as u32), 0);
        assert_ne!(hs_input(0, 4), 0);
        // Four zero bytes are not a command: the answer says so, as JSON.
        let n = hs_call();
        let answer = OUTPUT.with(|o| o.borrow().clone());
        assert_eq!(n, answer.len());
        assert!(answer.contains("\"ok\":false"), "{answer}");
        assert_eq!(hs_frame(), 0);
    }
}
