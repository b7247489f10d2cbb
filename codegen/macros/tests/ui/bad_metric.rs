// An inline spec whose metric has the wrong size for its space.
nhpid_macros::system! {
    system Bad {
        space x: R, y: R;
        metric diag(1);
        morse 0.5 * (x^2 + y^2);
        gains kp = 1, kd = 1, ki = 0;
    }
}

fn main() {}
