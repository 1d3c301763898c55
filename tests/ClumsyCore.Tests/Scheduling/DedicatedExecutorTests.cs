using ClumsyCore.Tests.Reliability;

namespace ClumsyCore.Tests.Scheduling;

/// <summary>
/// A <see cref="DedicatedExecutor"/> on its own, driving a scripted <see cref="DriveWork"/> in virtual
/// time: it replans first and whenever it is woken, runs the work at each deadline the work returns,
/// sleeps while the work is idle, aborts the work that throws, and leaves the clock once the work has
/// finished. (DriveTask's tests see it only through a movement.)
/// </summary>
public sealed class DedicatedExecutorTests
{
    private static readonly TimeSpan Limit = TimeSpan.FromSeconds(30);

    /// <summary>
    /// Replan, then the run at 20 ms, then the run at 50 ms, which finishes the work: each run on the
    /// executor's background thread, named as asked, with the clock's reading as its start; no wake-up
    /// overshoot is reported on a virtual clock; the thread is gone and has left the clock after Join.
    /// </summary>
    [Fact]
    public void ReplansFirst_ThenRunsAtEachDeadline_OnANamedBackgroundThreadOfItsOwn_AndLeavesTheClockWhenFinished() => HangGuard.Run(
        () =>
        {
            using var vt = new VirtualTime();
            var executor = new DedicatedExecutor(vt.Clock, "executor.one", DriveThreadPriority.RealTime);
            Thread? ranOn = null;
            bool? ranAsCurrent = null;
            bool? ranInBackground = null;
            var work = new ScriptedWork(vt.Clock, (kind, i) => (kind, i) switch
            {
                ("replan", 0) => VirtualTime.Ms(20),
                ("run", 0) => VirtualTime.Ms(50),
                _ => DriveWork.Finished,
            })
            {
                DuringRun = _ =>
                {
                    ranOn = Thread.CurrentThread;
                    ranAsCurrent = executor.IsCurrentThread;
                    ranInBackground = Thread.CurrentThread.IsBackground;
                },
            };

            executor.Add(work);
            Assert.False(executor.IsCurrentThread);
            Assert.False(executor.IsShared);
            vt.Clock.Wait(work.Done);
            executor.Join();

            Assert.Equal(["replan@0", "run@20 (now 20)", "run@50 (now 50)"], work.Log);
            Assert.NotNull(ranOn);
            Assert.Equal("executor.one", ranOn.Name);
            Assert.True(ranInBackground);
            Assert.True(ranAsCurrent);
            Assert.False(ranOn.IsAlive);
            Assert.Equal(GrantedPriority.Virtual, executor.Granted);
            Assert.Equal(0, work.ObservedWakes);
            Assert.Null(work.Aborted);
            Assert.Equal(1, vt.Clock.ParticipantCount); // only the test's thread
        },
        Limit,
        () => "dedicated executor: replan and runs");

    /// <summary>
    /// A work that is idle is neither replanned nor run until woken: at 100 ms the wake replans it
    /// (due at 130 ms). A wake before the executor started is forgotten (the first replan comes with
    /// the add), and a wake from the work's own run replans it at once, not at the deadline it returned.
    /// </summary>
    [Fact]
    public void AnIdleWork_SleepsUntilWoken_AWakeBeforeTheStartIsForgotten_AndOneFromItsOwnRunReplansAtOnce() => HangGuard.Run(
        () =>
        {
            using var vt = new VirtualTime();
            var executor = new DedicatedExecutor(vt.Clock, "executor.idle", DriveThreadPriority.Normal);
            var work = new ScriptedWork(vt.Clock, (kind, i) => (kind, i) switch
            {
                ("replan", 0) => DriveWork.Idle,
                ("replan", 1) => VirtualTime.Ms(130),
                ("run", 0) => VirtualTime.Ms(1000),
                ("replan", 2) => VirtualTime.Ms(150),
                _ => DriveWork.Finished,
            });
            work.DuringRun = i =>
            {
                if (i == 0)
                {
                    executor.Wake(work); // from the executor's own thread
                }
            };

            executor.Wake(work); // before the start
            executor.Add(work);
            vt.Clock.Sleep(TimeSpan.FromMilliseconds(100));
            Assert.Equal(["replan@0"], work.Log); // idle: nothing happened while nobody woke it

            executor.Wake(work);
            vt.Clock.Wait(work.Done);
            executor.Join();

            Assert.Equal(["replan@0", "replan@100", "run@130 (now 130)", "replan@130", "run@150 (now 150)"], work.Log);
            Assert.Equal(1, vt.Clock.ParticipantCount);
        },
        Limit,
        () => "dedicated executor: idle and wakes");

    /// <summary>A run that throws: the executor aborts the work with that exception, on its own thread, and still leaves the clock.</summary>
    [Fact]
    public void AWorkThatThrows_IsAbortedWithThatException_OnTheExecutorsThread_AndTheThreadStillLeavesTheClock() => HangGuard.Run(
        () =>
        {
            using var vt = new VirtualTime();
            var executor = new DedicatedExecutor(vt.Clock, "executor.throws", DriveThreadPriority.Normal);
            var failure = new InvalidDataException("the work's round failed");
            var work = new ScriptedWork(vt.Clock, (kind, _) => kind == "replan" ? VirtualTime.Ms(10) : throw failure);

            executor.Add(work);
            vt.Clock.Wait(work.Done);
            executor.Join();

            Assert.Same(failure, work.Aborted);
            Assert.True(work.AbortedOnExecutor);
            Assert.Equal(["replan@0", "run@10 (now 10)", "abort@10"], work.Log);
            Assert.Equal(1, vt.Clock.ParticipantCount);
        },
        Limit,
        () => "dedicated executor: a work that throws");

    /// <summary>An executor runs one work: a second is refused, naming it, and the first runs on untouched.</summary>
    [Fact]
    public void ASecondWork_IsRefused_NamingTheExecutor_AndTheFirstRunsOn() => HangGuard.Run(
        () =>
        {
            using var vt = new VirtualTime();
            var executor = new DedicatedExecutor(vt.Clock, "executor.once", DriveThreadPriority.Normal);
            var first = new ScriptedWork(vt.Clock, (kind, _) => kind == "replan" ? VirtualTime.Ms(10) : DriveWork.Finished);
            var second = new ScriptedWork(vt.Clock, (_, _) => DriveWork.Finished);

            executor.Add(first);
            var ex = Assert.Throws<InvalidOperationException>(() => executor.Add(second));
            vt.Clock.Wait(first.Done);
            executor.Join();

            Assert.Equal("The executor 'executor.once' already runs a work.", ex.Message);
            Assert.Equal(["replan@0", "run@10 (now 10)"], first.Log);
            Assert.Empty(second.Log);
            Assert.Equal(1, vt.Clock.ParticipantCount);
        },
        Limit,
        () => "dedicated executor: a second work");

    /// <summary>
    /// On the real-time clock the executor tells the work how late each timed sleep to its deadline
    /// woke (what the adaptive spin learns the host's wake-up lateness from), and its thread gets the
    /// priority it asked for. No timing is judged: only that sleeps to deadlines 5 ms ahead are
    /// reported, each with an overshoot of zero or more.
    /// </summary>
    [Fact]
    public void OnTheRealTimeClock_TheOvershootOfEachTimedSleep_IsReportedToTheWork()
    {
        var executor = new DedicatedExecutor(DriveClock.RealTime, "executor.rt", DriveThreadPriority.Normal);
        var work = new RealTimeWork(rounds: 10, aheadNs: 5_000_000);

        executor.Add(work);
        Assert.True(work.Done.Wait(Limit), "the work did not finish");
        executor.Join();

        long[] overshoots = work.Overshoots;
        Assert.NotEmpty(overshoots);
        Assert.All(overshoots, o => Assert.True(o >= 0, $"overshoot {o} ns"));
        Assert.Equal(GrantedPriority.Normal, executor.Granted);
    }

    /// <summary>A work on the real-time clock due <c>aheadNs</c> after each replan and run, for <c>rounds</c> runs; it keeps the wake-up overshoots it is told.</summary>
    private sealed class RealTimeWork(int rounds, long aheadNs) : DriveWork(null, null, 0)
    {
        private readonly List<long> _overshoots = [];
        private int _runs;

        public ManualResetEventSlim Done { get; } = new();

        public long[] Overshoots
        {
            get
            {
                lock (_overshoots)
                {
                    return [.. _overshoots];
                }
            }
        }

        public override long Run(ref long now)
        {
            if (++_runs == rounds)
            {
                Done.Set();
                return Finished;
            }

            return DriveClock.RealTime.Timestamp + aheadNs;
        }

        public override long Replan() => DriveClock.RealTime.Timestamp + aheadNs;

        public override void ObserveWake(long overshootNs)
        {
            lock (_overshoots)
            {
                _overshoots.Add(overshootNs);
            }
        }

        public override void Abort(Exception error) => Done.Set();
    }

    /// <summary>
    /// A work whose replans and runs return what its script says (by kind and by the call's number),
    /// logging each call with the clock's time in ms; it sets <see cref="Done"/> when it finishes or is aborted.
    /// </summary>
    private sealed class ScriptedWork(VirtualClock clock, Func<string, int, long> script) : DriveWork(null, null, 0)
    {
        private readonly List<string> _log = [];
        private int _replans;
        private int _runs;
        private int _observedWakes;
        private Thread? _executorThread;

        public ClockSignal Done { get; } = clock.CreateSignal();

        public Action<int>? DuringRun { get; set; }

        public Exception? Aborted { get; private set; }

        public bool AbortedOnExecutor { get; private set; }

        public int ObservedWakes => Volatile.Read(ref _observedWakes);

        public string[] Log
        {
            get
            {
                lock (_log)
                {
                    return [.. _log];
                }
            }
        }

        public override long Run(ref long now)
        {
            Record($"run@{Ms(clock.Timestamp)} (now {Ms(now)})");
            int i = _runs++;
            DuringRun?.Invoke(i);
            return Next(script("run", i));
        }

        public override long Replan()
        {
            _executorThread ??= Thread.CurrentThread;
            Record($"replan@{Ms(clock.Timestamp)}");
            return Next(script("replan", _replans++));
        }

        public override void ObserveWake(long overshootNs) => Interlocked.Increment(ref _observedWakes);

        public override void Abort(Exception error)
        {
            Record($"abort@{Ms(clock.Timestamp)}");
            Aborted = error;
            AbortedOnExecutor = ReferenceEquals(Thread.CurrentThread, _executorThread);
            Done.Set();
        }

        private static long Ms(long ns) => ns / 1_000_000;

        private long Next(long deadline)
        {
            if (deadline == Finished)
            {
                Done.Set();
            }

            return deadline;
        }

        private void Record(string entry)
        {
            lock (_log)
            {
                _log.Add(entry);
            }
        }
    }
}
