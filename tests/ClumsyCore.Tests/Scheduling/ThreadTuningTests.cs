namespace ClumsyCore.Tests.Scheduling;

/// <summary>
/// What <see cref="ThreadTuning"/> asks the operating system for and says it got, on a thread of its own; the expected
/// answer is probed on another fresh thread, since it depends on what the process may do (CAP_SYS_NICE, RLIMIT_NICE),
/// and what the thread then has is read back from the kernel. In the DefaultSpin collection, which runs alone: these
/// tests take places among the SCHED_FIFO loops (<see cref="ThreadTuning.FifoLoops"/>) and may change RLIMIT_NICE.
/// </summary>
[Collection(DefaultSpinGroup.Name)]
public sealed class ThreadTuningTests
{
    [Fact]
    public void Apply_Raised_GetsANiceValueWhereTheProcessMayRaiseOne_AndSaysWhetherItDid()
    {
        if (!LinuxNative.IsSupported)
        {
            return;
        }

        bool mayRaise = LinuxNativeTests.OnNewThread(() => LinuxNative.TrySetThreadNice(-10));

        (GrantedPriority granted, int slack) = LinuxNativeTests.OnNewThread(() => (ThreadTuning.Apply(DriveThreadPriority.Raised), LinuxNativeTests.GetTimerSlack()));

        Assert.Equal(mayRaise ? GrantedPriority.Raised : GrantedPriority.Refused, granted);
        Assert.Equal(1, slack); // and the thread's sleeps are not deferred by the default 50 µs of slack
    }

    [Fact]
    public void Apply_Normal_LeavesThePriority_ButSetsTheTimerSlack()
    {
        if (!LinuxNative.IsSupported)
        {
            return;
        }

        int fifoLoops = ThreadTuning.FifoLoops;

        (GrantedPriority granted, int slack) = LinuxNativeTests.OnNewThread(() => (ThreadTuning.Apply(DriveThreadPriority.Normal), LinuxNativeTests.GetTimerSlack()));

        Assert.Equal(GrantedPriority.Normal, granted);
        Assert.Equal(1, slack);
        ThreadTuning.Release(granted);
        Assert.Equal(fifoLoops, ThreadTuning.FifoLoops);
    }

    [Fact]
    public void ApplyWatchdog_GetsSchedFifoOrElseANiceValueWhereTheProcessMay_AndSaysWhichItGot()
    {
        if (!LinuxNative.IsSupported)
        {
            return;
        }

        bool mayFifo = LinuxNativeTests.OnNewThread(() => LinuxNative.TrySetThreadFifo(ThreadTuning.WatchdogFifoPriority));
        bool mayRaise = LinuxNativeTests.OnNewThread(() => LinuxNative.TrySetThreadNice(-15));
        GrantedPriority expected = mayFifo ? GrantedPriority.RealTime : mayRaise ? GrantedPriority.Raised : GrantedPriority.Refused;

        (GrantedPriority granted, int slack) = LinuxNativeTests.OnNewThread(() => (ThreadTuning.ApplyWatchdog(), LinuxNativeTests.GetTimerSlack()));

        Assert.Equal(expected, granted);

        // 1 ns asked; a kernel that keeps no timer slack for real-time threads (Linux 6.7 and later) reports 0 for a SCHED_FIFO one.
        Assert.True(slack == 1 || (granted == GrantedPriority.RealTime && slack == 0), $"timer slack {slack} ns with {granted}");
    }

    [Fact]
    public void Apply_RealTime_TakesSchedFifoAndAPlaceWhereTheProcessMay_ElseANiceValue_AndReleaseGivesThePlaceBack()
    {
        if (!LinuxNative.IsSupported)
        {
            return;
        }

        int before = ThreadTuning.FifoLoops; // a thread another test left blocked (on purpose) may hold a place
        bool mayFifo = LinuxNativeTests.OnNewThread(() => LinuxNative.TrySetThreadFifo(ThreadTuning.LoopFifoPriority));
        bool mayRaise = LinuxNativeTests.OnNewThread(() => LinuxNative.TrySetThreadNice(-10));
        int unraised = LinuxNativeTests.OnNewThread(KernelView.Nice);
        GrantedPriority expected = mayFifo && before < ThreadTuning.MaxFifoLoops ? GrantedPriority.RealTime : mayRaise ? GrantedPriority.Raised : GrantedPriority.Refused;

        (GrantedPriority granted, (int Policy, int Priority) scheduling, int nice, int held) = LinuxNativeTests.OnNewThread(() =>
            (ThreadTuning.Apply(DriveThreadPriority.RealTime), KernelView.Scheduling(), KernelView.Nice(), ThreadTuning.FifoLoops));

        Assert.Equal(expected, granted);
        if (granted == GrantedPriority.RealTime)
        {
            Assert.Equal((1, ThreadTuning.LoopFifoPriority), scheduling); // SCHED_FIFO at 20, and it holds a place
            Assert.Equal(before + 1, held);
        }
        else
        {
            Assert.Equal((0, 0), scheduling); // SCHED_OTHER; a place tried for and refused went back at once
            Assert.Equal(granted == GrantedPriority.Raised ? -10 : unraised, nice);
            Assert.Equal(before, held);
        }

        ThreadTuning.Release(GrantedPriority.Raised); // only a RealTime grant holds a place
        Assert.Equal(held, ThreadTuning.FifoLoops);
        ThreadTuning.Release(granted);
        Assert.Equal(before, ThreadTuning.FifoLoops);
    }

    [Fact]
    public void Allowed_a_nice_value_but_not_SCHED_FIFO_the_watchdog_gets_minus_15_and_a_loop_minus_10()
    {
        if (!LinuxNative.IsSupported)
        {
            return;
        }

        if (LinuxNativeTests.OnNewThread(() => LinuxNative.TrySetThreadFifo(ThreadTuning.WatchdogFifoPriority)))
        {
            // With CAP_SYS_NICE SCHED_FIFO is never refused, so the nice values are never used; the watchdog is above every loop.
            (GrantedPriority watchdog, (int Policy, int Priority) scheduling) = LinuxNativeTests.OnNewThread(() => (ThreadTuning.ApplyWatchdog(), KernelView.Scheduling()));
            Assert.Equal(GrantedPriority.RealTime, watchdog);
            Assert.Equal((1, ThreadTuning.WatchdogFifoPriority), scheduling);
            return;
        }

        int before = ThreadTuning.FifoLoops;

        // RLIMIT_NICE 35 lets a thread go down to nice -15 without CAP_SYS_NICE; SCHED_FIFO stays refused (RLIMIT_RTPRIO).
        // Raising the hard limit needs CAP_SYS_RESOURCE: a root process run without CAP_SYS_NICE has it (setpriv drops only
        // that one), a machine that grants neither does not, and there only the branch below runs.
        bool limited = KernelView.WithNiceLimit(35, () =>
        {
            (GrantedPriority watchdog, int watchdogNice, (int Policy, int Priority) watchdogScheduling) =
                LinuxNativeTests.OnNewThread(() => (ThreadTuning.ApplyWatchdog(), KernelView.Nice(), KernelView.Scheduling()));
            (GrantedPriority raised, int raisedNice) = LinuxNativeTests.OnNewThread(() => (ThreadTuning.Apply(DriveThreadPriority.Raised), KernelView.Nice()));
            (GrantedPriority realTime, int realTimeNice) = LinuxNativeTests.OnNewThread(() => (ThreadTuning.Apply(DriveThreadPriority.RealTime), KernelView.Nice()));

            Assert.Equal(GrantedPriority.Raised, watchdog);
            Assert.Equal(-15, watchdogNice);
            Assert.Equal((0, 0), watchdogScheduling);
            Assert.Equal(GrantedPriority.Raised, raised);
            Assert.Equal(-10, raisedNice);
            Assert.Equal(GrantedPriority.Raised, realTime); // SCHED_FIFO refused: the place goes back, the nice value instead
            Assert.Equal(-10, realTimeNice);
            Assert.Equal(before, ThreadTuning.FifoLoops);
        });

        if (!limited)
        {
            // The limit could not be raised (no CAP_SYS_RESOURCE): the watchdog gets what the process may give it.
            bool mayRaise = LinuxNativeTests.OnNewThread(() => LinuxNative.TrySetThreadNice(-15));
            Assert.Equal(mayRaise ? GrantedPriority.Raised : GrantedPriority.Refused, LinuxNativeTests.OnNewThread(ThreadTuning.ApplyWatchdog));
        }
    }

    [Theory]
    [InlineData(DriveThreadPriority.Normal, GrantedPriority.Normal, ThreadPriority.Normal)]
    [InlineData(DriveThreadPriority.Raised, GrantedPriority.Raised, ThreadPriority.AboveNormal)]
    [InlineData(DriveThreadPriority.RealTime, GrantedPriority.Raised, ThreadPriority.AboveNormal)]
    public void Off_Linux_Apply_SetsTheThreadsDotNetPriority_AndTakesNoFifoPlace(DriveThreadPriority asked, GrantedPriority expected, ThreadPriority priority)
    {
        int before = ThreadTuning.FifoLoops;

        (GrantedPriority granted, ThreadPriority set) = LinuxNativeTests.OnNewThread(() => (ThreadTuning.ApplyAs(asked, native: false), Thread.CurrentThread.Priority));

        Assert.Equal(expected, granted);
        Assert.Equal(priority, set);
        Assert.Equal(before, ThreadTuning.FifoLoops);
    }

    [Fact]
    public void Off_Linux_the_watchdog_is_raised_like_a_loop()
    {
        (GrantedPriority granted, ThreadPriority set) = LinuxNativeTests.OnNewThread(() => (ThreadTuning.ApplyWatchdogAs(native: false), Thread.CurrentThread.Priority));

        Assert.Equal(GrantedPriority.Raised, granted);
        Assert.Equal(ThreadPriority.AboveNormal, set);
    }
}
