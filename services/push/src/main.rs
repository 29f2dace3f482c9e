mod detector;
fn main() {}
