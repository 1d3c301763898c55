using ClumsyCore.Tests.Pilot;
using ClumsyCore.Tests.Reliability;

namespace ClumsyCore.Tests.Queueing;

/// <summary>
/// Asynchronous queue actions and <see cref="SimpleAgvInterface.WaitIdleAsync"/>, on a virtual clock
/// driven from the test thread: every outcome and every virtual timestamp is the same on every run.
/// </summary>
public sealed class AsyncQueueTests
{
    private static readonly TimeSpan Limit = TimeSpan.FromSeconds(60);

    private static DriveTaskOptions Options(PilotBase pilot, string name = "async") =>
        new() { Clock = pilot.Clock, Interval = TimeSpan.FromMilliseconds(20), Name = name };

    private static IEnumerable<bool> Drive(PilotBase pilot, double speed, int ticks = int.MaxValue, Action<int>? onTick = null)
    {
        for (int i = 0; i < ticks; i++)
        {
            pilot.DObject.Set(speed, 0);
            onTick?.Invoke(i);
            yield return true;
        }

        pilot.DObject.Set(0, 0);
    }

    [Fact]
    public void AsyncAction_AwaitsADriveTaskAndADelay_ContinuationsOnTheQueueThread_AtExactVirtualTimes()
    {
        HangGuard.Run(
            () =>
            {
                using var vt = new VirtualTime();
                using var pilot = new TestPilot(vt.Clock);
                using var q = new SimpleAgvInterface(pilot);
                TimeProvider time = vt.Clock.AsTimeProvider();
                var threads = new List<string?>();
                var stamps = new List<long>();
                int after = 0;
                q.Queue("async", async ct =>
                {
                    threads.Add(Thread.CurrentThread.Name);
                    stamps.Add(vt.Clock.Timestamp);
                    int why = await DriveTask.WaitDriveTaskBegin(pilot.Bind(Drive(pilot, 200, ticks: 5)), Options(pilot)).WaitAsync(ct);
                    Assert.Equal(0, why);
                    threads.Add(Thread.CurrentThread.Name);
                    stamps.Add(vt.Clock.Timestamp);
                    await Task.Delay(TimeSpan.FromMilliseconds(250), time, ct);
                    threads.Add(Thread.CurrentThread.Name);
                    stamps.Add(vt.Clock.Timestamp);
                });
                q.Queue("sync after", () => after++);

                q.WaitIdle();

                Assert.Equal(QueueItemState.Done, q.queueInfo[0].State);
                Assert.Equal(QueueItemState.Done, q.queueInfo[1].State);
                Assert.Equal(1, after);
                Assert.All(threads, n => Assert.Equal("SimpleAgvInterface.Queue", n));
                Assert.Equal(0, q.queueInfo[0].stopped_reason);

                // The movement's 6 MoveNext() calls (5 ticks and the last) at 0, 20, … 100 ms; then 250 ms.
                Assert.Equal([0L, VirtualTime.Ms(100), VirtualTime.Ms(350)], stamps);
                Assert.True(pilot.AllDrivesZero());
            },
            Limit,
            () => "async action");
    }

    [Fact]
    public void AsyncAction_ThatThrowsBeforeOrAfterItsFirstAwait_FailsItsRowLikeASyncAction()
    {
        HangGuard.Run(
            () =>
            {
                using var vt = new VirtualTime();
                using var q = new SimpleAgvInterface(vt.Clock);
                TimeProvider time = vt.Clock.AsTimeProvider();
                var early = new InvalidDataException("before the first await");
                var late = new InvalidDataException("after an await");
                var ran = new List<string>();

                q.Queue("early", new QueueAction("throws", _ => throw early), new QueueAction("skipped", () => ran.Add("early-2")));
                q.Queue("late", new QueueAction("throws later", async ct =>
                {
                    await Task.Delay(TimeSpan.FromMilliseconds(10), time, ct);
                    throw late;
                }), new QueueAction("skipped", () => ran.Add("late-2")));
                q.Queue("null", new QueueAction("returns null", _ => null!));
                q.Queue("goes on", () => ran.Add("next"));

                q.WaitIdle();

                IReadOnlyList<QueueRowInfo> info = q.queueInfo;
                Assert.Same(early, info[0].exception);
                Assert.Same(late, info[1].exception);
                Assert.Equal([QueueItemState.Failed, QueueItemState.Skipped], info[0].ActionStates);
                Assert.Equal([QueueItemState.Failed, QueueItemState.Skipped], info[1].ActionStates);
                Assert.Contains("returned a null task", Assert.IsType<InvalidOperationException>(info[2].exception).Message, StringComparison.Ordinal);
                Assert.Equal(["next"], ran);
                Assert.Equal(QueueState.Idle, q.State); // an ordinary failure does not halt
            },
            Limit,
            () => "async failures");
    }

    [Fact]
    public void Stop_ZeroesTheDrivesFirst_ThenCancelsTheActionsToken_FailingTheRowAndSkippingTheRest()
    {
        HangGuard.Run(
            () =>
            {
                using var vt = new VirtualTime();
                using var pilot = new TestPilot(vt.Clock);
                using var q = new SimpleAgvInterface(pilot);
                bool? zeroWhenCancelled = null;
                DriveTask? started = null;
                int skippedRan = 0;

                q.Queue("drives", async ct =>
                {
                    ct.Register(() => zeroWhenCancelled = pilot.AllDrivesZero());
                    started = DriveTask.WaitDriveTaskBegin(pilot.Bind(Drive(pilot, 400)), Options(pilot));
                    await Task.Delay(Timeout.InfiniteTimeSpan, vt.Clock.AsTimeProvider(), ct); // only the token ends it
                });
                q.Queue("never", () => skippedRan++);

                vt.Clock.Sleep(TimeSpan.FromMilliseconds(200));
                Assert.False(pilot.AllDrivesZero());
                Assert.Equal(1, q.Stop("operator stop"));
                q.WaitIdle();

                Assert.True(zeroWhenCancelled);
                QueueRowInfo row = q.queueInfo[0];
                Assert.Equal(QueueItemState.Failed, row.State);
                Assert.IsAssignableFrom<OperationCanceledException>(row.exception);
                Assert.Equal(StopReason.StopRequested, started!.StopReason);
                Assert.Equal(QueueItemState.Skipped, q.queueInfo[1].State);
                Assert.Equal(0, skippedRan);
                Assert.Equal(QueueState.Idle, q.State); // a queue stop is not a safety stop
                Assert.True(pilot.AllDrivesZero());
            },
            Limit,
            () => "async stop");
    }

    public enum Flow
    {
        /// <summary>The DriveTask is started and awaited on the queue's thread.</summary>
        QueueThread,

        /// <summary>The action catches the DriveStoppedException and completes normally.</summary>
        Swallowed,

        /// <summary>The DriveTask is started on a thread-pool thread within the action's flow.</summary>
        ThreadPool,
    }

    [Theory]
    [InlineData(Flow.QueueThread)]
    [InlineData(Flow.Swallowed)]
    [InlineData(Flow.ThreadPool)]
    public void WatchdogStop_InAnAsyncAction_FailsTheRow_AndHaltsTheQueueUntilResume(Flow flow)
    {
        HangGuard.Run(
            () =>
            {
                using var vt = new VirtualTime();
                using var pilot = new TestPilot(vt.Clock);
                pilot.Timeout = TimeSpan.FromMilliseconds(100);
                using var q = new SimpleAgvInterface(pilot);
                int laterRan = 0;
                IEnumerable<bool> Stalls() => pilot.Bind(Drive(pilot, 300, onTick: i =>
                {
                    if (i == 3)
                    {
                        vt.Clock.Sleep(TimeSpan.FromSeconds(1)); // blocked inside MoveNext(): the watchdog must stop it
                    }
                }));

                q.Queue("stalls", new QueueAction("stalls", async ct =>
                {
                    DriveTask task = flow == Flow.ThreadPool
                        ? await Task.Run(() => DriveTask.WaitDriveTaskBegin(Stalls(), Options(pilot)), ct)
                        : DriveTask.WaitDriveTaskBegin(Stalls(), Options(pilot));
                    try
                    {
                        await task.WaitAsync(ct);
                    }
                    catch (DriveStoppedException) when (flow == Flow.Swallowed)
                    {
                        // "handled": the row must fail all the same
                    }
                }), new QueueAction("rest of row", () => laterRan += 100));
                q.Queue("later", () => laterRan++);

                q.WaitIdle(); // returns at the halt

                QueueRowInfo row = q.queueInfo[0];
                Assert.Equal(QueueState.Halted, q.State);
                Assert.Same(row, q.HaltedBy);
                Assert.Equal(QueueItemState.Failed, row.State);
                Assert.Equal(StopReason.Watchdog, row.SafetyStop);
                Assert.Equal(StopReason.Watchdog, Assert.IsType<DriveStoppedException>(row.exception).Reason);
                Assert.True(pilot.AllDrivesZero());
                vt.Clock.Sleep(TimeSpan.FromSeconds(2));
                Assert.Equal(0, laterRan); // halted: nothing moves on by itself

                q.Resume();
                q.WaitIdle();
                Assert.Equal(1, laterRan);
                Assert.Equal(QueueState.Idle, q.State);
            },
            Limit,
            () => $"async watchdog {flow}");
    }

    [Fact]
    public void WaitIdleAsync_CompletesWhenTheQueueIsIdle_AndAtOnceWhenItIs()
    {
        HangGuard.Run(
            () =>
            {
                using var vt = new VirtualTime();
                using var q = new SimpleAgvInterface(vt.Clock);
                Assert.True(q.WaitIdleAsync().IsCompletedSuccessfully);

                q.Queue("takes time", () => vt.Clock.Sleep(TimeSpan.FromSeconds(1)));
                Task idle = q.WaitIdleAsync();
                Assert.False(idle.IsCompleted);
                vt.Clock.Sleep(TimeSpan.FromMilliseconds(500));
                Assert.False(idle.IsCompleted);

                q.WaitIdle();
                Assert.True(idle.IsCompletedSuccessfully); // completed before WaitIdle was released
                Assert.True(q.WaitIdleAsync().IsCompletedSuccessfully);
            },
            Limit,
            () => "WaitIdleAsync");
    }

    [Fact]
    public void WaitIdleAsync_Cancelled_AbandonsTheWaitOnly()
    {
        HangGuard.Run(
            () =>
            {
                using var vt = new VirtualTime();
                using var q = new SimpleAgvInterface(vt.Clock);
                int ran = 0;
                q.Queue("takes time", () =>
                {
                    vt.Clock.Sleep(TimeSpan.FromSeconds(1));
                    ran++;
                });
                using var cts = new CancellationTokenSource();
                Task idle = q.WaitIdleAsync(cts.Token);
                cts.Cancel();
                Assert.True(idle.IsCanceled);
                Assert.True(q.WaitIdleAsync(cts.Token).IsCanceled);

                q.WaitIdle();
                Assert.Equal(1, ran);
                Assert.Equal(QueueItemState.Done, q.queueInfo[0].State);
            },
            Limit,
            () => "WaitIdleAsync cancelled");
    }

    [Fact]
    public void WaitIdleAndWaitIdleAsync_FromTheQueuesOwnWork_AreRefused_OnAnyThreadOfTheActionsFlow()
    {
        HangGuard.Run(
            () =>
            {
                using var vt = new VirtualTime();
                using var q = new SimpleAgvInterface(vt.Clock);
                var refused = new List<string>();
                void Expect(string what, Action call)
                {
                    try
                    {
                        call();
                        refused.Add(what + ": allowed");
                    }
                    catch (InvalidOperationException e) when (e.Message.Contains("own work", StringComparison.Ordinal))
                    {
                        refused.Add(what);
                    }
                }

                q.Changed += (_, e) =>
                {
                    if (e.ActionIndex == -1 && e.State == QueueItemState.Running && e.Row.Index == 0)
                    {
                        Expect("handler async", () => q.WaitIdleAsync());
                    }
                };
                q.Queue("own", async ct =>
                {
                    Expect("queue thread sync", q.WaitIdle);
                    Expect("queue thread async", () => q.WaitIdleAsync());
                    await Task.Run(
                        () =>
                        {
                            Expect("pool sync", q.WaitIdle);
                            Expect("pool async", () => q.WaitIdleAsync());
                        },
                        ct);
                });

                q.WaitIdle();

                Assert.Equal(QueueItemState.Done, q.queueInfo[0].State);
                Assert.Equal(["handler async", "queue thread sync", "queue thread async", "pool sync", "pool async"], refused);
            },
            Limit,
            () => "own work");
    }

    [Fact]
    public void StopBeforeAnAsyncActionStarts_SkipsIt_AndAQueueAfterAStopRunsNormally()
    {
        HangGuard.Run(
            () =>
            {
                using var vt = new VirtualTime();
                using var q = new SimpleAgvInterface(vt.Clock);
                int ran = 0;
                q.Pause();
                q.Queue("waiting", async _ =>
                {
                    ran += 100;
                    await Task.CompletedTask;
                });
                Assert.Equal(1, q.Stop());
                q.Resume();
                q.Queue("after the stop", async ct =>
                {
                    await Task.Delay(TimeSpan.FromMilliseconds(5), vt.Clock.AsTimeProvider(), ct);
                    ran++;
                });
                q.WaitIdle();

                Assert.Equal(1, ran);
                Assert.Equal(QueueItemState.Skipped, q.queueInfo[0].State);
                Assert.Equal(QueueItemState.Done, q.queueInfo[1].State);
            },
            Limit,
            () => "stop before start");
    }

    [Fact]
    public void QueueAction_AsyncAndSyncForms_StayConsistent()
    {
        int calls = 0;
        var a = new QueueAction("a", _ =>
        {
            calls++;
            return Task.CompletedTask;
        });
        Assert.True(a.IsAsync);
        a.Run(); // the blocking form
        Assert.Equal(1, calls);

        QueueAction sync = a with { Run = () => calls += 10 };
        Assert.False(sync.IsAsync);
        Assert.Null(sync.RunAsync);
        sync.Run();
        Assert.Equal(11, calls);

        QueueAction back = sync with { RunAsync = _ => Task.CompletedTask };
        Assert.True(back.IsAsync);
        Assert.Throws<ArgumentNullException>(() => new QueueAction("x", (Func<CancellationToken, Task>)null!));
        Assert.Throws<ArgumentNullException>(() => new QueueAction(null!, _ => Task.CompletedTask));
        Assert.Equal("action", ((QueueAction)(Func<CancellationToken, Task>)(_ => Task.CompletedTask)).Name);
        using var vt = new VirtualTime();
        using var q = new SimpleAgvInterface(vt.Clock);
        Assert.Throws<ArgumentException>(() => q.Queue("bad", (Func<CancellationToken, Task>)null!));
        Assert.Throws<ArgumentException>(() => q.Queue(Array.Empty<Func<CancellationToken, Task>>()));
    }
}
