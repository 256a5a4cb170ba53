fn main() {
    println!("lumiere (Embree {})", lumiere::embree::version());
}
