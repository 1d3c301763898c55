using System.Runtime.CompilerServices;
using ClumsyCore;

namespace Clumsy.Bench;

/// <summary>What one run of a contender reports beside the timestamps its movement logged.</summary>
internal sealed class ChunkOutcome
{
    /// <summary>The engine's own statistics (DriveTask contenders only).</summary>
    public DriveTaskStatistics? EngineStats { get; init; }

    /// <summary>The engine's lateness histogram buckets (DriveTask contenders only).</summary>
    public IReadOnlyList<(long LowerNs, long UpperNs, int Count)>? EngineBuckets { get; init; }

    /// <summary>Timer callbacks that found the previous one still running and were skipped.</summary>
    public int Overlaps { get; init; }

    /// <summary>Whether the run was cut off by the bench's time guard.</summary>
    public bool TimedOut { get; init; }

    /// <summary>
    /// Where the contender's own schedule starts counting periods (timer creation, the DriveTask's
    /// deadline 0), on <see cref="DriveClock.RealTime"/>; null when it is the first tick itself (the seed loop).
    /// </summary>
    public long? ScheduleOrigin { get; init; }

    /// <summary>The spin the DriveTask had at its end (<see cref="DriveTask.Spin"/>: the default's last advice), DriveTask contenders only.</summary>
    public TimeSpan? SpinAtEnd { get; init; }
}

/// <summary>A way to call a movement's <c>MoveNext()</c> every period.</summary>
internal abstract class Contender
{
    /// <summary>A short id, used in file names and progress lines.</summary>
    public abstract string Id { get; }

    /// <summary>The name in the tables.</summary>
    public abstract string Title { get; }

    /// <summary>One line on how it waits.</summary>
    public abstract string Description { get; }

    /// <summary>Whether this is a DriveTask (the engine under test).</summary>
    public virtual bool IsDriveTask => false;

    /// <summary>Every contender of the latency section, in table order.</summary>
    public static IReadOnlyList<Contender> All { get; } =
    [
        new SeedLoop(),
        new PeriodicTimerLoop(),
        new ThreadingTimerLoop(),
        new DriveTaskContender(DriveTaskMode.OldDefault),
        new DriveTaskContender(DriveTaskMode.Default),
        new DriveTaskContender(DriveTaskMode.Precision),
        new DriveTaskContender(DriveTaskMode.NoSpin),
    ];

    /// <summary>Runs <paramref name="movement"/> to its end at <paramref name="period"/>, or until <paramref name="guard"/> fires.</summary>
    public abstract ChunkOutcome Run(IEnumerable<bool> movement, TimeSpan period, CancellationToken guard);

    /// <summary>A flag set from another thread.</summary>
    private sealed class Flag
    {
        private volatile bool _set;

        public bool IsSet => _set;

        public void Set() => _set = true;
    }

    /// <summary>The seed's loop as written: a new AboveNormal thread, <c>MoveNext(); Thread.Sleep(interval)</c>.</summary>
    private sealed class SeedLoop : Contender
    {
        public override string Id => "seed-loop";

        public override string Title => "seed loop (Thread.Sleep)";

        public override string Description => "new Thread(AboveNormal): `while (!stopToken) { if (!e.MoveNext()) break; Thread.Sleep(interval); }` — relative sleeps, so it drifts";

        public override ChunkOutcome Run(IEnumerable<bool> movement, TimeSpan period, CancellationToken guard)
        {
            var stop = new Flag();
            IEnumerator<bool> e = movement.GetEnumerator();
            using CancellationTokenRegistration reg = guard.Register(stop.Set);
            var thread = new Thread(() =>
            {
                try
                {
                    while (!stop.IsSet)
                    {
                        if (!e.MoveNext())
                        {
                            break;
                        }

                        Thread.Sleep(period);
                    }
                }
                finally
                {
                    e.Dispose();
                }
            })
            {
                IsBackground = true,
                Priority = ThreadPriority.AboveNormal,
                Name = "seed-loop",
            };
            thread.Start();
            thread.Join();
            return new ChunkOutcome { TimedOut = stop.IsSet };
        }
    }

    /// <summary><c>await periodicTimer.WaitForNextTickAsync()</c> on the thread pool.</summary>
    private sealed class PeriodicTimerLoop : Contender
    {
        public override string Id => "periodic-timer";

        public override string Title => "PeriodicTimer";

        public override string Description => "`using var t = new PeriodicTimer(P); e.MoveNext(); while (await t.WaitForNextTickAsync()) e.MoveNext();` on the thread pool";

        public override ChunkOutcome Run(IEnumerable<bool> movement, TimeSpan period, CancellationToken guard)
        {
            using IEnumerator<bool> e = movement.GetEnumerator();
            var origin = new StrongBox<long>();
            bool timedOut = Task.Run(() => LoopAsync(e, period, origin, guard)).GetAwaiter().GetResult();
            return new ChunkOutcome { TimedOut = timedOut, ScheduleOrigin = origin.Value };
        }

        private static async Task<bool> LoopAsync(IEnumerator<bool> e, TimeSpan period, StrongBox<long> origin, CancellationToken guard)
        {
            origin.Value = DriveClock.RealTime.Timestamp;
            using var timer = new PeriodicTimer(period);
            if (!e.MoveNext())
            {
                return false;
            }

            try
            {
                while (await timer.WaitForNextTickAsync(guard))
                {
                    if (!e.MoveNext())
                    {
                        return false;
                    }
                }
            }
            catch (OperationCanceledException)
            {
                return true;
            }

            return false;
        }
    }

    /// <summary>A <see cref="System.Threading.Timer"/> whose callback calls <c>MoveNext()</c> every period.</summary>
    private sealed class ThreadingTimerLoop : Contender
    {
        public override string Id => "threading-timer";

        public override string Title => "System.Threading.Timer";

        public override string Description => "`new Timer(_ => e.MoveNext(), null, 0, P)`; a callback that finds the previous one still running is skipped (counted)";

        public override ChunkOutcome Run(IEnumerable<bool> movement, TimeSpan period, CancellationToken guard)
        {
            using var done = new ManualResetEventSlim();
            IEnumerator<bool> e = movement.GetEnumerator();
            var state = new TimerState(e, done);
            bool timedOut;
            long origin = DriveClock.RealTime.Timestamp;
            var timer = new Timer(static s => ((TimerState)s!).Tick(), state, TimeSpan.Zero, period);
            try
            {
                using CancellationTokenRegistration reg = guard.Register(done.Set);
                done.Wait(CancellationToken.None);
                timedOut = !state.Ended;
            }
            finally
            {
                using var disposed = new ManualResetEvent(false);
                if (timer.Dispose(disposed))
                {
                    disposed.WaitOne();
                }

                e.Dispose();
            }

            return new ChunkOutcome { Overlaps = state.Overlaps, TimedOut = timedOut, ScheduleOrigin = origin };
        }

        private sealed class TimerState(IEnumerator<bool> e, ManualResetEventSlim done)
        {
            private int _busy;

            private int _overlaps;

            private volatile bool _ended;

            public int Overlaps => Volatile.Read(ref _overlaps);

            public bool Ended => _ended;

            public void Tick()
            {
                if (Interlocked.Exchange(ref _busy, 1) != 0)
                {
                    Interlocked.Increment(ref _overlaps);
                    return;
                }

                try
                {
                    if (!_ended && !done.IsSet && !e.MoveNext())
                    {
                        _ended = true;
                        done.Set();
                    }
                }
                finally
                {
                    Volatile.Write(ref _busy, 0);
                }
            }
        }
    }

    /// <summary>Which settings a DriveTask contender runs with.</summary>
    internal enum DriveTaskMode
    {
        /// <summary>The defaults before issue 15, set explicitly: nice −10 and a fixed spin of 1 % of P, at most 200 µs.</summary>
        OldDefault,

        /// <summary>Today's default options: SCHED_FIFO where the process may have it, and the adaptive spin.</summary>
        Default,

        /// <summary>The precision recipe: a long fixed spin and SCHED_FIFO.</summary>
        Precision,

        /// <summary>
        /// SCHED_FIFO and no spin at all: each tick is as late as the host's timer wake-up, so this contender
        /// measures, in the same run, the lateness a spin has to cover (the host's floor, not a way to run a task).
        /// </summary>
        NoSpin,
    }

    /// <summary>The engine: the defaults before and after issue 15, its precision option (a longer spin + SCHED_FIFO), or no spin (the host's wake-ups).</summary>
    private sealed class DriveTaskContender(DriveTaskMode mode) : Contender
    {
        /// <summary>
        /// The precision option's spin: the last <c>min(P / 2, 1 ms)</c> before each deadline. On this host a SCHED_FIFO
        /// thread's absolute sleep overshoots by more than 200 µs on ~0.5 % of wake-ups and by more than 1 ms on ~0.07 %
        /// (measured standalone), so a 200 µs spin leaves the p99 to the wake-ups; 1 ms covers them at 5 % of a core for 20 ms.
        /// </summary>
        public static TimeSpan PrecisionSpin(TimeSpan period) => TimeSpan.FromTicks(Math.Min(period.Ticks / 2, TimeSpan.TicksPerMillisecond));

        /// <summary>The spin the defaults had before issue 15: 1 % of P, at most 200 µs.</summary>
        public static TimeSpan OldDefaultSpin(TimeSpan period) => TimeSpan.FromTicks(Math.Min(period.Ticks / 100, TimeSpan.FromMicroseconds(200).Ticks));

        public override string Id => mode switch
        {
            DriveTaskMode.OldDefault => "drivetask-old-default",
            DriveTaskMode.Default => "drivetask-default",
            DriveTaskMode.NoSpin => "drivetask-no-spin",
            _ => "drivetask-precision",
        };

        public override string Title => mode switch
        {
            DriveTaskMode.OldDefault => "DriveTask defaults before",
            DriveTaskMode.Default => "DriveTask default",
            DriveTaskMode.NoSpin => "DriveTask, no spin (the host's wake-ups)",
            _ => "DriveTask precision",
        };

        public override string Description => mode switch
        {
            DriveTaskMode.OldDefault => "the defaults before issue 15, set explicitly: `DriveTaskOptions.Spin` = 1 % of P (at most 200 µs), `DriveThreadPriority.Raised` (nice −10)",
            DriveTaskMode.Default => "`DriveClock.RealTime`, default options: absolute futex deadline; `DriveThreadPriority.RealTime` (SCHED_FIFO 20, else nice −10); the adaptive spin (starts at 1 % of P, then the 99.5th percentile of the observed wake-up overshoot + 10 µs, at most 2.5 % of P)",
            DriveTaskMode.NoSpin => "`DriveTaskOptions.Spin = TimeSpan.Zero` + `DriveThreadPriority.RealTime`: an absolute futex sleep to each deadline and no spin, so each tick is as late as the host wakes the thread (what a spin has to cover)",
            _ => "`DriveClock.RealTime` + `DriveTaskOptions.Spin = min(P/2, 1 ms)` (sleep to 1 ms before each 20 ms deadline, 500 µs at 1 ms, then spin) + `DriveThreadPriority.RealTime` (SCHED_FIFO 20, else nice −10)",
        };

        public override bool IsDriveTask => true;

        public override ChunkOutcome Run(IEnumerable<bool> movement, TimeSpan period, CancellationToken guard)
        {
            var options = mode switch
            {
                DriveTaskMode.OldDefault => new DriveTaskOptions { Clock = DriveClock.RealTime, Interval = period, Name = "bench-old-default", Priority = DriveThreadPriority.Raised, Spin = OldDefaultSpin(period) },
                DriveTaskMode.Default => new DriveTaskOptions { Clock = DriveClock.RealTime, Interval = period, Name = "bench-default" },
                DriveTaskMode.NoSpin => new DriveTaskOptions { Clock = DriveClock.RealTime, Interval = period, Name = "bench-no-spin", Priority = DriveThreadPriority.RealTime, Spin = TimeSpan.Zero },
                _ => new DriveTaskOptions { Clock = DriveClock.RealTime, Interval = period, Name = "bench-precision", Priority = DriveThreadPriority.RealTime, Spin = PrecisionSpin(period) },
            };
            DriveTask task = DriveTask.WaitDriveTaskBegin(movement, options);
            bool timedOut = false;
            using (CancellationTokenRegistration reg = guard.Register(() => task.Stop()))
            {
                try
                {
                    task.Wait();
                }
                catch (DriveStoppedException)
                {
                    timedOut = true;
                }
            }

            return new ChunkOutcome { EngineStats = task.Statistics, EngineBuckets = task.GetLatenessHistogram(), TimedOut = timedOut, ScheduleOrigin = task.StartTimestamp, SpinAtEnd = task.Spin };
        }
    }
}
