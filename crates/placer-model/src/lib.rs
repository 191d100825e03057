//! smoke
use burn::prelude::*;
#[test]
fn smoke() {
    let device = Device::flex();
    let a = Tensor::<4>::ones([2, 3, 4, 5], &device);
    let b = Tensor::<4>::ones([2, 1, 1, 5], &device);
    let c = a.clone() + b;
    println!("add {:?}", c.dims());
    let m = Tensor::<4>::ones([2, 1, 5, 6], &device);
    let r = a.clone().matmul(m);
    println!("mm {:?}", r.dims());
    let mask = Tensor::<4, Bool>::from_data(
        TensorData::new(
            vec![
                true, false, true, false, true, false, true, false, true, true,
            ],
            [2, 1, 1, 5],
        ),
        &device,
    );
    let f = a.mask_fill(mask, -1e9);
    println!("mf {:?}", f.dims());
    let i = Tensor::<1, Int>::from_data(TensorData::new(vec![1i64, 2], [2]), &device);
    let v: Vec<i64> = i.into_data().to_vec().unwrap();
    println!("{v:?}");
}
