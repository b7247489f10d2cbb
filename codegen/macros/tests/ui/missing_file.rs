// A spec path that does not exist: the error names it and says what it is relative to.
nhpid_macros::system!("specs/no_such_system.nhpid");

fn main() {}
