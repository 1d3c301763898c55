using System.Collections;
using ClumsyCore.Tests.Pilot;

namespace ClumsyCore.Tests.Reliability;

/// <summary>
/// Public API misuse not covered by Scheduling/DriveTaskMisuseTests: DriveTasks started from
/// inside a movement or a condition (same pilot, another pilot, another clock), sequences whose
/// enumerator is null or whose GetEnumerator or Current throws. Never a hang, never a pilot left
/// driven, never a clock participant left behind.
/// </summary>
public sealed class NestedAndMisuseTests
{
    private static readonly TimeSpan Limit = TimeSpan.FromSeconds(20);

    private static DriveTaskOptions Options(DriveClock clock, string name) => new() { Clock = clock, Interval = TimeSpan.FromMilliseconds(20), Name = name };

    private static IEnumerable<bool> Drive(PilotBase pilot, double speed, int ticks, Action<int>? onTick = null)
    {
        for (int k = 0; k < ticks; k++)
        {
            foreach (DObject d in pilot.Writers.OfType<DObject>())
            {
                d.Set(speed, 0.1);
            }

            onTick?.Invoke(k);
            yield return true;
        }
    }

    [Fact]
    public void WaitDriveTask_InsideAMovement_OnTheSamePilot_FaultsTheOuterTaskNamingIt() => HangGuard.Run(
        () =>
        {
            using var vt = new VirtualTime();
            using var pilot = new TestPilot(vt.Clock, drives: 2);
            var inner = new Counted(Drive(pilot, 999, 5));
            int? nestedResult = null;
            var outer = new Counted(Drive(pilot, 300, 100, k =>
            {
                if (k == 2)
                {
                    nestedResult = DriveTask.WaitDriveTask(PilotStopTests.Bound(pilot, inner), Options(vt.Clock, "inner"));
                }
            }));

            var task = DriveTask.WaitDriveTaskBegin(PilotStopTests.Bound(pilot, outer), Options(vt.Clock, "outer"));
            var ex = Assert.Throws<InvalidOperationException>(() => task.Wait());

            Assert.Contains("'outer'", ex.Message, StringComparison.Ordinal);
            Assert.Contains("already driven", ex.Message, StringComparison.Ordinal);
            Assert.Null(nestedResult);
            Assert.Equal(StopReason.Faulted, task.StopReason);
            Assert.Equal(VirtualTime.Ms(40), vt.Clock.Timestamp); // failed at tick 2, at once
            Assert.Equal((1, 0, 1), (inner.Enumerators, inner.MoveNexts, inner.Disposed));
            Assert.Equal(1, outer.Disposed);
            Assert.True(pilot.AllDrivesZero());
            Assert.Null(pilot.CurrentTask);

            // The pilot is not left driven: the next task runs.
            Assert.Equal(0, DriveTask.WaitDriveTask(PilotStopTests.Bound(pilot, Drive(pilot, 10, 2)), Options(vt.Clock, "after")));
        },
        Limit,
        () => "nested WaitDriveTask on the same pilot");

    [Fact]
    public void WaitDriveTaskBegin_InsideACondition_OnTheSamePilot_FaultsTheTask() => HangGuard.Run(
        () =>
        {
            using var vt = new VirtualTime();
            using var pilot = new TestPilot(vt.Clock);
            var inner = new Counted(Drive(pilot, 999, 5));
            IEnumerable<bool> Condition()
            {
                yield return false;
                DriveTask.WaitDriveTaskBegin(PilotStopTests.Bound(pilot, inner), Options(vt.Clock, "from-condition"));
                yield return true;
            }

            var task = DriveTask.WaitDriveTaskBegin(PilotStopTests.Bound(pilot, Drive(pilot, 300, 100)), Options(vt.Clock, "outer"));
            task.DoUntil(Condition());

            var ex = Assert.Throws<InvalidOperationException>(() => task.Wait());
            Assert.Contains("'outer'", ex.Message, StringComparison.Ordinal);
            Assert.Equal((1, 0, 1), (inner.Enumerators, inner.MoveNexts, inner.Disposed));
            Assert.True(pilot.AllDrivesZero());
            Assert.Null(pilot.CurrentTask);
            Assert.Equal(2, vt.Clock.ParticipantCount); // this thread and the pilot's watchdog
        },
        Limit,
        () => "nested WaitDriveTaskBegin from a condition");

    [Fact]
    public void WaitDriveTask_InsideAMovement_OnAnotherPilot_RunsNested_ShorterThanTheTimeout() => HangGuard.Run(
        () =>
        {
            using var vt = new VirtualTime();
            using var a = new TestPilot(vt.Clock, name: "agv-a") { Timeout = TimeSpan.FromMilliseconds(300) };
            using var b = new TestPilot(vt.Clock, name: "agv-b") { Timeout = TimeSpan.FromMilliseconds(300) };
            int? nested = null;
            long nestedEnded = -1;
            var outer = new Counted(Drive(a, 300, 5, k =>
            {
                if (k == 2)
                {
                    // 5 ticks on B from 40 ms: ends at 140 ms, 100 ms < A's 300 ms timeout.
                    nested = DriveTask.WaitDriveTask(PilotStopTests.Bound(b, Drive(b, 150, 5)), Options(vt.Clock, "nested"));
                    nestedEnded = vt.Clock.Timestamp;
                }
            }));

            var task = DriveTask.WaitDriveTaskBegin(PilotStopTests.Bound(a, outer), Options(vt.Clock, "outer"));

            Assert.Equal(0, task.Wait());
            Assert.Equal(0, nested);
            Assert.Equal(VirtualTime.Ms(140), nestedEnded);

            // Tick 2 overran to 140 ms; the next tick runs at that slot, in phase: 140, 160, end at 180.
            Assert.Equal(VirtualTime.Ms(180), vt.Clock.Timestamp);
            Assert.Equal((1L, 4L), (task.Statistics.Overruns, task.Statistics.MissedSlots));
            Assert.Equal(0, a.WatchdogStops);
            Assert.Equal(0, b.WatchdogStops);
            Assert.Equal(300, a.DObject.vCmd);
            Assert.Equal(150, b.DObject.vCmd);
            Assert.Null(a.CurrentTask);
            Assert.Null(b.CurrentTask);
        },
        Limit,
        () => "nested WaitDriveTask on another pilot, shorter than the timeout");

    [Fact]
    public void WaitDriveTask_InsideAMovement_OnAnotherPilot_LongerThanTheTimeout_TheOuterWatchdogStopsTheOuterOnly() => HangGuard.Run(
        () =>
        {
            using var vt = new VirtualTime();
            using var a = new TestPilot(vt.Clock, name: "agv-a") { Timeout = TimeSpan.FromMilliseconds(100) };
            using var b = new TestPilot(vt.Clock, name: "agv-b") { Timeout = TimeSpan.FromMilliseconds(100) };
            int? nested = null;
            double aSpeedWhileNestedRan = double.NaN;
            var outer = new Counted(Drive(a, 300, 100, k =>
            {
                if (k == 2)
                {
                    // 10 ticks on B from 40 ms to 240 ms; A's last cycle ended at 20 ms, so A's
                    // watchdog fires at 120 ms while the outer movement is blocked in MoveNext().
                    nested = DriveTask.WaitDriveTask(
                        PilotStopTests.Bound(b, Drive(b, 150, 10, j => aSpeedWhileNestedRan = j == 9 ? a.DObject.vCmd : aSpeedWhileNestedRan)),
                        Options(vt.Clock, "nested"));
                    a.DObject.Set(777, 0); // the outer's late write after its watchdog stop
                }
            }));

            var task = DriveTask.WaitDriveTaskBegin(PilotStopTests.Bound(a, outer), Options(vt.Clock, "outer"));
            var ex = Assert.Throws<DriveStoppedException>(() => task.Wait());

            Assert.Equal(StopReason.Watchdog, ex.Reason);
            Assert.Contains("100 ms", ex.Message, StringComparison.Ordinal); // the cycle age at the stop
            Assert.Equal(0, nested); // the nested task on B was not touched
            Assert.Equal(0, aSpeedWhileNestedRan); // A was already zero while B still drove
            Assert.Equal(VirtualTime.Ms(240), vt.Clock.Timestamp); // the outer ends when its MoveNext returns
            Assert.Equal(1, a.WatchdogStops);
            Assert.Equal(0, b.WatchdogStops);
            Assert.True(a.AllDrivesZero());
            Assert.Equal(1, a.RefusedWrites);
            Assert.Equal(150, b.DObject.vCmd); // B ended normally: left as its movement set it
            Assert.Equal(1, outer.Disposed);
            Assert.Null(a.CurrentTask);
            Assert.Null(b.CurrentTask);
        },
        Limit,
        () => "nested WaitDriveTask on another pilot, longer than the timeout");

    [Fact]
    public void WaitDriveTask_InsideAMovement_OnAPilotOfAnotherVirtualClock_TheOuterClockStandsStill() => HangGuard.Run(
        () =>
        {
            using var vt = new VirtualTime();
            VirtualClock other = DriveClock.CreateVirtual();
            using var a = new TestPilot(vt.Clock, name: "agv-a") { Timeout = TimeSpan.FromMilliseconds(100) };
            var b = new TestPilot(other, name: "agv-b") { Timeout = TimeSpan.FromMilliseconds(100) };
            int? nested = null;
            long aTimeBefore = -1;
            long aTimeAfter = -1;
            long bTimeAtLastTick = -1;
            var outer = new Counted(Drive(a, 300, 5, k =>
            {
                if (k == 2)
                {
                    aTimeBefore = vt.Clock.Timestamp;

                    // 500 ms on B's clock, five times A's timeout: A's loop thread waits on B's
                    // clock as a visitor and holds A's time still meanwhile.
                    nested = DriveTask.WaitDriveTask(PilotStopTests.Bound(b, Drive(b, 150, 25, j => bTimeAtLastTick = other.Timestamp)), Options(other, "nested"));
                    aTimeAfter = vt.Clock.Timestamp;
                }
            }));

            var task = DriveTask.WaitDriveTaskBegin(PilotStopTests.Bound(a, outer), Options(vt.Clock, "outer"));

            Assert.Equal(0, task.Wait());
            Assert.Equal(0, nested);
            Assert.Equal(aTimeBefore, aTimeAfter);
            Assert.Equal(VirtualTime.Ms(480), bTimeAtLastTick);
            Assert.Equal(VirtualTime.Ms(100), vt.Clock.Timestamp);
            Assert.Equal(0, a.WatchdogStops);

            // B's clock has no participant left but its watchdog, so it runs ahead freely (its
            // rule (b) may already have zeroed the drive the nested task left); nothing hangs.
            Assert.True(other.Timestamp >= VirtualTime.Ms(500));
            b.Dispose();

            Assert.Equal(0, other.ParticipantCount);
        },
        Limit,
        () => "nested WaitDriveTask on another virtual clock");

    [Fact]
    public void Movement_WhoseGetEnumeratorReturnsNull_IsRefused_ThePilotStaysFree() => HangGuard.Run(
        () =>
        {
            using var vt = new VirtualTime();
            using var pilot = new TestPilot(vt.Clock);
            int baseline = vt.Clock.ParticipantCount;

            var ex = Assert.Throws<InvalidOperationException>(() => DriveTask.WaitDriveTaskBegin(PilotStopTests.Bound(pilot, new NullEnumerable()), Options(vt.Clock, "null-movement")));

            Assert.Contains("GetEnumerator() returned null", ex.Message, StringComparison.Ordinal);
            Assert.Null(pilot.CurrentTask);
            Assert.Equal(baseline, vt.Clock.ParticipantCount);
            Assert.Equal(0, DriveTask.WaitDriveTask(PilotStopTests.Bound(pilot, Drive(pilot, 10, 2)), Options(vt.Clock, "after")));
        },
        Limit,
        () => "null enumerator movement");

    [Fact]
    public void Movement_WhoseGetEnumeratorThrows_ThrowsThat_ThePilotStaysFree() => HangGuard.Run(
        () =>
        {
            using var vt = new VirtualTime();
            using var pilot = new TestPilot(vt.Clock);
            int baseline = vt.Clock.ParticipantCount;
            var boom = new InvalidDataException("no enumerator today");

            var ex = Assert.Throws<InvalidDataException>(() => DriveTask.WaitDriveTask(PilotStopTests.Bound(pilot, new ThrowingEnumerable(boom)), Options(vt.Clock, "throwing-get")));

            Assert.Same(boom, ex);
            Assert.Null(pilot.CurrentTask);
            Assert.Equal(baseline, vt.Clock.ParticipantCount);
            Assert.Equal(0, DriveTask.WaitDriveTask(PilotStopTests.Bound(pilot, Drive(pilot, 10, 2)), Options(vt.Clock, "after")));
        },
        Limit,
        () => "throwing GetEnumerator");

    [Fact]
    public void Condition_WhoseGetEnumeratorReturnsNullOrThrows_IsRefused_TheTaskGoesOn() => HangGuard.Run(
        () =>
        {
            using var vt = new VirtualTime();
            using var pilot = new TestPilot(vt.Clock);
            var movement = new Counted(Drive(pilot, 200, 5));
            var task = DriveTask.WaitDriveTaskBegin(PilotStopTests.Bound(pilot, movement), Options(vt.Clock, "null-condition"));
            var boom = new InvalidDataException("no condition today");

            var ex = Assert.Throws<InvalidOperationException>(() => task.DoUntil(new NullEnumerable()));
            Assert.Contains("GetEnumerator() returned null", ex.Message, StringComparison.Ordinal);
            Assert.Same(boom, Assert.Throws<InvalidDataException>(() => task.DoUntil(new ThrowingEnumerable(boom), 4)));

            // Neither refusal took an id or left anything registered.
            Assert.Equal(1, task.DoUntil(NeverFires()));
            Assert.Equal(0, task.Wait());
            Assert.Equal(200, pilot.DObject.vCmd);
            Assert.Equal(1, movement.Disposed);
        },
        Limit,
        () => "null or throwing condition enumerator");

    [Fact]
    public void Condition_WhoseCurrentThrows_FaultsTheTaskWithThatException_AllDisposed() => HangGuard.Run(
        () =>
        {
            using var vt = new VirtualTime();
            using var pilot = new TestPilot(vt.Clock);
            var movement = new Counted(Drive(pilot, 200, 1000));
            var boom = new InvalidDataException("Current is broken");
            var condition = new CurrentThrows(boom, throwAfter: 3);
            var other = new Counted(NeverFires());
            var task = DriveTask.WaitDriveTaskBegin(PilotStopTests.Bound(pilot, movement), Options(vt.Clock, "current-throws"));
            task.DoUntil(condition);
            task.DoUntil(other);

            Assert.Same(boom, Assert.Throws<InvalidDataException>(() => task.Wait()));
            Assert.Equal(StopReason.Faulted, task.StopReason);
            Assert.Equal(1, condition.Disposed);
            Assert.Equal(1, other.Disposed);
            Assert.Equal(1, movement.Disposed);
            Assert.True(pilot.AllDrivesZero());
            Assert.Equal(VirtualTime.Ms(60), vt.Clock.Timestamp);
        },
        Limit,
        () => "condition whose Current throws");

    private static IEnumerable<bool> NeverFires()
    {
        while (true)
        {
            yield return false;
        }
    }

    private sealed class NullEnumerable : IEnumerable<bool>
    {
        public IEnumerator<bool> GetEnumerator() => null!;

        IEnumerator IEnumerable.GetEnumerator() => GetEnumerator();
    }

    private sealed class ThrowingEnumerable(Exception ex) : IEnumerable<bool>
    {
        public IEnumerator<bool> GetEnumerator() => throw ex;

        IEnumerator IEnumerable.GetEnumerator() => GetEnumerator();
    }
}
