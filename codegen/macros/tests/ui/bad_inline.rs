// An inline spec with an unknown name: the spec's diagnostic, as the CLI renders it.
nhpid_macros::system! {
    system Bad {
        space x: R;
        metric diag(1);
        morse 0.5 * xx^2;
        gains kp = 1, kd = 1, ki = 0;
    }
}

fn main() {}
