//! smoke
use burn::nn::{Linear, LinearConfig};
use burn::optim::{AdamConfig, GradientsParams};
use burn::prelude::*;

#[derive(Module, Debug)]
pub struct Tiny {
    l: Linear,
}

#[test]
fn smoke() {
    let device = Device::flex().autodiff();
    device.seed(1);
    let mut m = Tiny {
        l: LinearConfig::new(4, 2).init(&device),
    };
    let mut opt = AdamConfig::new().init();
    for _ in 0..3 {
        let x = Tensor::<2>::ones([3, 4], &device);
        let y = m.l.forward(x);
        let loss = y.powi_scalar(2).mean();
        println!("{}", loss.clone().into_scalar::<f32>());
        let g = loss.backward();
        let gp = GradientsParams::from_grads(g, &m);
        m = opt.step(1e-2, m, gp);
    }
}
