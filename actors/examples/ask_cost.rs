//! Example: the floor of the actor runtime's cost, one kameo message round trip.
//!
//! A trivial actor on the same current-thread runtime with paused time that `skyrelay run`
//! uses, asked in the three ways a lockstep driver can: `ask(..).await` one at a time,
//! `ask(..).enqueue()` to two actors then await both (what `driver.rs` does), and `tell` with
//! the replies sent back through one shared channel. Prints nanoseconds per message. The
//! mission's lockstep tick sends about 4.4 messages (at 10 ms), so this times 4.4 is the least
//! a tick of actor traffic can cost (ARCHITECTURE.md, "Why a lockstep tick coarser than the
//! physics step").
//!
//! ```text
//! cargo run --release --example ask_cost
//! ```

use std::time::Instant;

use kameo::prelude::*;

/// Adds what it is sent and answers with the running sum.
#[derive(Debug)]
struct Adder(u64);

impl Actor for Adder {
    type Args = Self;
    type Error = kameo::error::Infallible;

    async fn on_start(args: Self::Args, _me: ActorRef<Self>) -> Result<Self, Self::Error> {
        Ok(args)
    }
}

/// Ask: add and reply.
struct Add(u64);

impl Message<Add> for Adder {
    type Reply = u64;

    async fn handle(&mut self, msg: Add, _ctx: &mut Context<Self, Self::Reply>) -> Self::Reply {
        self.0 += msg.0;
        self.0
    }
}

/// Tell: add and send the sum back on the given channel.
struct AddTo(u64, tokio::sync::mpsc::UnboundedSender<u64>);

impl Message<AddTo> for Adder {
    type Reply = ();

    async fn handle(&mut self, msg: AddTo, _ctx: &mut Context<Self, Self::Reply>) {
        self.0 += msg.0;
        // The receiver lives as long as the loop that waits for this.
        let _ = msg.1.send(self.0);
    }
}

fn main() -> anyhow::Result<()> {
    // Assembly: the runtime `skyrelay run` uses.
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_time()
        .start_paused(true)
        .build()?;
    rt.block_on(async {
        let a = Adder::spawn_with_mailbox(Adder(0), kameo::mailbox::unbounded());
        let b = Adder::spawn_with_mailbox(Adder(0), kameo::mailbox::unbounded());
        let n = 100_000u64;
        let per_message_ns =
            |t: Instant, messages: u64| t.elapsed().as_secs_f64() * 1e9 / messages as f64;

        // Measurement: best of 3 for each pattern.
        let (mut sequential, mut paired, mut told) = (f64::MAX, f64::MAX, f64::MAX);
        for _ in 0..3 {
            let t = Instant::now();
            for i in 0..n {
                a.ask(Add(i)).await?;
            }
            sequential = sequential.min(per_message_ns(t, n));

            let t = Instant::now();
            for i in 0..n {
                let pa = a.ask(Add(i)).enqueue().await?;
                let pb = b.ask(Add(i)).enqueue().await?;
                pa.await?;
                pb.await?;
            }
            paired = paired.min(per_message_ns(t, 2 * n));

            let (tx, mut rx) = tokio::sync::mpsc::unbounded_channel();
            let t = Instant::now();
            for i in 0..n {
                a.tell(AddTo(i, tx.clone())).await?;
                b.tell(AddTo(i, tx.clone())).await?;
                anyhow::ensure!(rx.recv().await.is_some() && rx.recv().await.is_some());
            }
            told = told.min(per_message_ns(t, 2 * n));
        }
        println!("ask, awaited one by one       {sequential:6.0} ns per message");
        println!("ask, two enqueued then awaited {paired:6.0} ns per message (the driver's way)");
        println!("tell + one shared reply channel {told:6.0} ns per message");
        println!(
            "lockstep tick floor (4.4 msgs) {:6.2} µs",
            4.4 * paired.min(told) / 1e3
        );
        let _ = a.stop_gracefully().await;
        let _ = b.stop_gracefully().await;
        a.wait_for_shutdown().await;
        b.wait_for_shutdown().await;
        anyhow::Ok(())
    })
}
