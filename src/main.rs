fn main() {
    println!("mudra");
}
